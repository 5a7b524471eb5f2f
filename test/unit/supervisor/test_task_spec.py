"""Task files: the shipped ones load; every class of error is refused with one named line."""

import copy
import pathlib

import numpy as np
import pytest
import yaml

from online_behavior_selection.supervisor.core import command_fields
from online_behavior_selection.supervisor.task_spec import TaskFileError, load_task

TASKS = pathlib.Path(__file__).resolve().parents[3] / "config" / "tasks"


@pytest.mark.parametrize("name", ["drawer_opening", "ball_grasping"])
def test_shipped_tasks_load(name):
    task = load_task(TASKS / f"{name}.yaml")
    assert task.task == name
    assert np.allclose(task.transition.sum(axis=0), 1)
    assert np.allclose(np.diag(task.transition), 0.95)
    assert all(s.controller.name for s in task.states)


@pytest.mark.parametrize(
    "wrench, state",
    [
        # wrenches read in simulated episodes, compensated with the measured tool load
        # (python -m online_behavior_selection.supervisor.ft_fit ... --agreement), tool frame
        ([0.2, 0.0, -0.2, 0.0, -0.05, 0.0], "free_space"),  # free space (vision splits pregrasp)
        ([0.0, 0.2, -4.7, 0.05, 0.0, 0.0], "front_plate_contact"),  # pushing the plate
        ([-0.45, 0.07, -2.04, 0.0, 0.0, 0.0], "front_plate_contact"),  # the slide, servo -5 N
        ([-7.0, 0.0, -5.0, 0.0, 0.1, 0.14], "handle_grasped"),  # the slide blocked by the bar
        ([-5.5, 0.1, -7.5, 0.0, -0.1, 0.0], "handle_grasped"),  # landed on the bar, still pushing
        ([-5.3, 2.0, 1.8, 0.07, -0.11, 0.25], "handle_grasped"),  # pulling the rolling drawer
        ([-3.5, 0.3, 0.8, 0.03, -0.17, 0.09], "handle_grasped"),  # pulling, fingers hooked
        ([-5.6, 0.1, 5.3, 0.06, -0.13, 0.2], "drawer_open"),  # pulling against the open stop
    ],
)
def test_drawer_ft_models_name_the_measured_contacts(wrench, state):
    task = load_task(TASKS / "drawer_opening.yaml")
    ll = task.ft_model().log_likelihood(wrench)
    best = task.state_names[int(np.argmax(ll))]
    # free_space and pregrasp share the FT model
    assert best == state or {best, state} == {"free_space", "pregrasp"}


def test_drawer_task_has_the_papers_states_and_fitted_forces():
    task = load_task(TASKS / "drawer_opening.yaml")
    assert task.state_names == [
        "free_space",
        "pregrasp",
        "front_plate_contact",
        "handle_grasped",
        "drawer_open",
    ]
    by = {s.name: s for s in task.states}
    std = {name: np.sqrt(np.diag(s.ft_covariance)) for name, s in by.items()}
    # fitted (supervisor/ft_fit/): no std below the paper's free-space noise I6(1/5, 1/20)
    for name in ("free_space", "pregrasp", "front_plate_contact", "handle_grasped"):
        assert np.all(std[name] >= np.sqrt([0.2] * 3 + [0.05] * 3) - 1e-3), name
    # free space and pre-grasp: one model, near zero with the measured tool load
    assert np.allclose(by["free_space"].ft_mean, by["pregrasp"].ft_mean)
    assert np.all(np.abs(by["free_space"].ft_mean) < 0.3)
    # the plate pushes back (Fz < 0) by less than the slide's -5 N servo asks while sliding
    assert -3.0 < by["front_plate_contact"].ft_mean[2] < -1.0
    # the bar: pressed (Fz -5) and pulled (Fz > 0), so spread in Fz; palm side loaded (Fx < 0)
    assert by["handle_grasped"].ft_mean[0] < -4.0 and std["handle_grasped"][2] > 3.0
    # not fitted (too few samples at the stop): the paper's pull against the stop
    assert np.allclose(by["drawer_open"].ft_mean, [-5, 0, 5, 0, -0.1, 0])
    assert by["free_space"].controller.type == "ibvs"
    assert by["front_plate_contact"].controller.servo_axes == (
        False,
        False,
        True,
        False,
        False,
        False,
    )


def test_grasp_task_fitted_models():
    task = load_task(TASKS / "ball_grasping.yaml")
    by = {s.name: s for s in task.states}
    floor = np.array([2, 2, 2, 0.5, 0.5, 0.5])  # the task's free-space covariance
    for s in task.states:
        assert np.all(np.diag(s.ft_covariance) >= floor - 1e-6), s.name
    # the plate's Fz is spread (the ball pinched and lifted), the views share one model
    assert np.diag(by["pushing_front_plate"].ft_covariance)[2] > 4.0
    views = [by[n].ft_mean for n in ("view_front", "view_high", "view_steep", "top_down")]
    assert all(np.allclose(v, views[0]) for v in views) and np.all(np.abs(views[0]) < 0.3)
    # pushing down presses on the floor; on the plate the palm side is loaded
    assert by["pushing_down"].ft_mean[2] < -2.0 and by["pushing_front_plate"].ft_mean[0] < -4.0


@pytest.mark.parametrize(
    "wrench, state",
    [
        # measured in simulated ball episodes (undisturbed seed 2), compensated with the
        # measured tool load (supervisor/ft_fit read_bag), 0.5 s means
        ([0.04, 0.0, -0.01, 0.0, -0.04, 0.0], "top_down"),  # looking down, no contact
        ([-3.51, 0.51, -4.29, -0.1, -0.15, 0.06], "pushing_down"),  # sliding on the floor
        ([-6.11, -0.14, 3.15, 0.02, -0.47, 0.02], "pushing_front_plate"),  # lifting the ball
        ([-5.52, -0.03, -1.04, -0.02, -0.53, 0.04], "pushing_front_plate"),  # squeezing it
    ],
)
def test_grasp_ft_models_name_the_measured_contacts(wrench, state):
    task = load_task(TASKS / "ball_grasping.yaml")
    ll = task.ft_model().log_likelihood(wrench)
    best = task.state_names[int(np.argmax(ll))]
    views = {"view_front", "view_high", "view_steep", "top_down"}  # one FT model
    assert best == state or {best, state} <= views


def test_grasp_task_servos_the_hand_behind_the_ball():
    task = load_task(TASKS / "ball_grasping.yaml")
    top_down = {s.name: s for s in task.states}["top_down"].controller
    assert top_down.type == "ball_servo"
    offset = np.array(top_down.target_offset)
    # behind the ball, away from the front plate: palm side (tool x) toward the ball
    assert 0.10 <= -offset[0] <= 0.14 and offset[1] == 0


def test_ball_servo_target_offset_refused_out_of_range(tmp_path):
    def mutate(data):
        ball = yaml.safe_load((TASKS / "ball_grasping.yaml").read_text())
        data.clear()
        data.update(ball)
        data["states"][3]["controller"]["target_offset"] = [-0.9, 0, 0]

    _refused(tmp_path, mutate, "states.top_down.controller.target_offset[0]", "-0.9")


def test_target_offset_only_for_the_ball_servo(tmp_path):
    _refused(
        tmp_path,
        _set(["states", 1, "controller", "target_offset"], [0.1, 0, 0]),
        "target_offset",
        "unknown key",
    )


@pytest.mark.parametrize("flag", ["center_on_ball", "center_on_contact"])
def test_centring_flags_are_read_for_impedance_controllers(tmp_path, flag):
    data = yaml.safe_load((TASKS / "ball_grasping.yaml").read_text())
    by_name = {s["name"]: s["controller"] for s in data["states"]}
    by_name["pushing_down"][flag] = True
    by_name["pushing_front_plate"].pop(flag, None)
    path = tmp_path / "centred.yaml"
    path.write_text(yaml.safe_dump(data))
    by = {s.name: s.controller for s in load_task(path).states}
    assert by["pushing_down"].type == "impedance" and getattr(by["pushing_down"], flag)
    assert not getattr(by["pushing_front_plate"], flag)  # default off


@pytest.mark.parametrize("flag", ["center_on_ball", "center_on_contact"])
def test_centring_flags_must_be_bools(tmp_path, flag):
    _refused(
        tmp_path,
        _set(["states", 1, "controller", flag], "yes"),
        "states.",
        flag,
        "yes",
        "must be true or false",
    )


@pytest.mark.parametrize("flag", ["center_on_ball", "center_on_contact"])
def test_centring_flags_only_for_impedance(tmp_path, flag):
    _refused(
        tmp_path,
        _set(["states", 0, "controller", flag], True),
        flag,
        "unknown key",
    )


def test_pull_waits_while_the_fingers_close(tmp_path):
    data = _base()
    data["states"][3]["controller"]["motion_delay"] = 2.0
    path = tmp_path / "delay.yaml"
    path.write_text(yaml.safe_dump(data))
    pull = {s.name: s for s in load_task(path).states}["handle_grasped"].controller
    assert (
        pull.motion_delay == 2.0 and command_fields(pull, "handle_grasped")["motion_delay"] == 2.0
    )
    _refused(
        tmp_path,
        _set(["states", 3, "controller", "motion_delay"], -1.0),
        "states.handle_grasped.controller.motion_delay",
        "-1.0",
    )
    _refused(
        tmp_path,
        _set(["states", 0, "controller", "motion_delay"], 1.0),  # IBVS has no speed
        "motion_delay",
        "unknown key",
    )


def _base():
    return yaml.safe_load((TASKS / "drawer_opening.yaml").read_text())


def _refused(tmp_path, mutate, *expected):
    data = copy.deepcopy(_base())
    mutate(data)
    path = tmp_path / "bad_task.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(TaskFileError) as info:
        load_task(path)
    message = str(info.value)
    assert "\n" not in message
    assert str(path) in message
    for part in expected:
        assert part in message, message
    return message


def _set(path, value):
    def mutate(data):
        node = data
        for key in path[:-1]:
            node = node[key]
        node[path[-1]] = value

    return mutate


CASES = [
    ("unknown top key", _set(["colour"], "red"), "colour", "unknown key"),
    ("unknown state key", _set(["states", 0, "ft", "meen"], [0] * 6), "meen", "unknown key"),
    ("missing states", lambda d: d.pop("states"), "states", "is missing"),
    ("mean wrong shape", _set(["states", 1, "ft", "mean"], [0, 0, 0]), "states.pregrasp.ft.mean"),
    (
        "mean not numbers",
        _set(["states", 1, "ft", "mean"], ["a"] * 6),
        "states.pregrasp.ft.mean[0]",
    ),
    (
        "covariance not SPD",
        _set(["states", 2, "ft", "covariance_diagonal"], [1, 1, -1, 1, 1, 1]),
        "front_plate_contact.ft.covariance",
        "positive definite",
    ),
    (
        "covariance not symmetric",
        _set(
            ["states", 4, "ft", "covariance"],  # drawer_open: a state with no covariance
            [[1 if i == j else (0.5 if i < j else 0) for j in range(6)] for i in range(6)],
        ),
        "symmetric positive definite",
    ),
    ("covariance wrong shape", _set(["states", 4, "ft", "covariance"], [[1, 0], [0, 1]]), "6 rows"),
    (
        "state without controller",
        lambda d: d["states"][3].pop("controller"),
        "handle_grasped.controller",
        "needs a controller",
    ),
    (
        "unknown controller type",
        _set(["states", 0, "controller", "type"], "teleport"),
        "teleport",
        "unknown controller type",
    ),
    (
        "unknown controller key",
        _set(["states", 1, "controller", "target_view"], "x"),
        "target_view",
        "unknown key",
    ),
    (
        "ibvs without view",
        lambda d: d["states"][0]["controller"].pop("target_view"),
        "target_view",
        "is missing",
    ),
    (
        "non-unit direction",
        _set(["states", 1, "controller", "motion_direction"], [0, 0, 2]),
        "unit vector",
    ),
    ("bad servo axis", _set(["states", 2, "controller", "servo_axes"], ["fq"]), "servo_axes", "fq"),
    (
        "inflation out of range",
        _set(["states", 3, "controller", "hand_inflation"], 1.5),
        "hand_inflation",
        "1.5",
    ),
    ("duplicate state", _set(["states", 1, "name"], "free_space"), "duplicate state name"),
    ("bad self probability", _set(["transition"], {"self_probability": 1.5}), "self_probability"),
    (
        "both transition forms",
        _set(["transition"], {"self_probability": 0.9, "matrix": [[1]]}),
        "exactly one",
    ),
    (
        "matrix wrong size",
        _set(["transition"], {"matrix": [[1, 0], [0, 1]]}),
        "transition.matrix",
        "5 rows",
    ),
    ("matrix columns", _set(["transition"], {"matrix": [[0.5] * 5] * 5}), "columns must sum to 1"),
    ("unknown initial state", _set(["initial_state"], "nowhere"), "initial_state", "nowhere"),
    (
        "class not declared",
        _set(["states", 0, "vision_class"], "kitchen"),
        "kitchen",
        "not in vision.classes",
    ),
    ("too few states", _set(["states"], []), "states", "at least 2"),
]


@pytest.mark.parametrize("case", CASES, ids=[c[0] for c in CASES])
def test_refuses(tmp_path, case):
    _label, mutate, *expected = case
    _refused(tmp_path, mutate, *expected)


def test_full_matrix_accepted(tmp_path):
    data = _base()
    k = len(data["states"])
    A = np.full((k, k), 0.1 / (k - 1))
    np.fill_diagonal(A, 0.9)
    data["transition"] = {"matrix": A.tolist()}
    path = tmp_path / "task.yaml"
    path.write_text(yaml.safe_dump(data))
    assert np.allclose(load_task(path).transition, A)


def test_unreadable_and_invalid_yaml(tmp_path):
    with pytest.raises(TaskFileError, match="cannot read"):
        load_task(tmp_path / "missing.yaml")
    bad = tmp_path / "broken.yaml"
    bad.write_text("task: [unclosed\n")
    with pytest.raises(TaskFileError, match="not valid YAML"):
        load_task(bad)


def test_check_task_cli_prints_one_line_per_file(tmp_path):
    import subprocess
    import sys

    repo = TASKS.parents[1]
    bad = tmp_path / "bad.yaml"
    data = _base()
    data["states"][2]["ft"]["covariance_diagonal"] = [1, 1, 0, 1, 1, 1]
    bad.write_text(yaml.safe_dump(data))
    good = TASKS / "drawer_opening.yaml"
    r = subprocess.run(
        [sys.executable, str(repo / "scripts" / "check_task"), str(good), str(bad)],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 1
    assert r.stdout.count("\n") == 1 and "ok, task drawer_opening" in r.stdout
    err = r.stderr.strip().splitlines()
    assert len(err) == 1
    assert str(bad) in err[0] and "states.front_plate_contact.ft.covariance" in err[0]
