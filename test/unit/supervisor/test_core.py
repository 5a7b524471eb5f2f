"""SupervisorCore on the shipped task files: FT-only sequences, vision mapping, one controller."""

import pathlib

import numpy as np
import pytest

from online_behavior_selection.supervisor.core import SupervisorCore, command_fields, hold_fields
from online_behavior_selection.supervisor.params import ParameterError, read_parameters
from online_behavior_selection.supervisor.task_spec import load_task

TASKS = pathlib.Path(__file__).resolve().parents[3] / "config" / "tasks"


def drive(core, wrench, n, t0=0.0, noise=0.0, rng=None):
    d = None
    for i in range(n):
        w = np.asarray(wrench, float)
        if noise:
            w = w + rng.normal(0, noise, 6)
        d = core.update(w, t0 + i * 0.002)
    return d


def test_reactive_follows_ft_signatures_of_drawer_states():
    task = load_task(TASKS / "drawer_opening.yaml")
    core = SupervisorCore(task, "reactive")
    rng = np.random.default_rng(0)
    # measured contact wrenches (test_task_spec.py names them)
    sequence = [
        ([-0.45, 0.07, -2.04, 0, 0, 0], "front_plate_contact"),  # the slide
        ([-7, 0, -5, 0, 0.1, 0.14], "handle_grasped"),  # the slide blocked by the bar
        ([-5, 0, 5, 0, -0.1, 0], "drawer_open"),
        ([-0.45, 0.07, -2.04, 0, 0, 0], "front_plate_contact"),  # out of order: reactive follows
    ]
    for wrench, expected in sequence:
        d = drive(core, wrench, 25, noise=0.3, rng=rng)
        assert task.state_names[d.map_index] == expected
        assert task.state_names[d.selected_index] == expected


def test_linear_baseline_gets_stuck_after_out_of_order_contact():
    """The paper's light disturbance: a push during the approach advances the linear plan."""
    task = load_task(TASKS / "drawer_opening.yaml")
    classes = ["drawer_far", "pregrasp_view", "front_plate_view"]
    core = SupervisorCore(task, "linear", vision_classes=classes)
    drive(core, np.zeros(6), 10)
    assert core.selected == 0  # free space and pre-grasp look alike to FT: no advance
    core.add_vision_evidence(np.log([0.1, 0.8, 0.1]))
    drive(core, np.zeros(6), 1)
    assert task.state_names[core.selected] == "pregrasp"
    # the push: FT looks like front-plate contact, the plan advances and never comes back (with
    # the fitted models, whose handle_grasped is spread wide, free space then advances it on)
    push = [0, 0.2, -4.7, 0.05, 0, 0]  # pushing the plate, measured (test_task_spec.py)
    drive(core, push, 5)
    assert task.state_names[core.selected] == "front_plate_contact"
    drive(core, np.zeros(6), 100)
    assert core.selected >= task.state_names.index("front_plate_contact")
    # the reactive supervisor returns to the approach once the push is over
    reactive = SupervisorCore(task, "reactive", vision_classes=classes)
    drive(reactive, push, 5)
    d = drive(reactive, np.zeros(6), 100)
    assert task.state_names[d.selected_index] in ("free_space", "pregrasp")


def test_vision_separates_states_with_equal_ft():
    task = load_task(TASKS / "drawer_opening.yaml")
    core = SupervisorCore(
        task, "reactive", vision_classes=["front_plate_view", "drawer_far", "pregrasp_view"]
    )
    d = drive(core, np.zeros(6), 5)
    assert np.all(np.isnan(d.vision_log_likelihood))
    core.add_vision_evidence(np.log([0.05, 0.05, 0.9]))  # says pregrasp_view
    d = core.update(np.zeros(6), 1.0)
    assert task.state_names[d.selected_index] == "pregrasp"
    # states sharing a class share the likelihood
    ll = d.vision_log_likelihood
    assert ll[2] == ll[3] == ll[4] == pytest.approx(np.log(0.05))
    # evidence is used once: the next update has none
    assert np.all(np.isnan(core.update(np.zeros(6), 1.002).vision_log_likelihood))
    with pytest.raises(ValueError, match="lack"):
        core.set_vision_classes(["drawer_far"])


def test_each_decision_names_one_controller_and_sequence_counts_changes():
    task = load_task(TASKS / "ball_grasping.yaml")
    core = SupervisorCore(task, "reactive")
    seqs = []
    means = {s.name: s.ft_mean for s in task.states}
    for state in ("view_front", "pushing_down", "pushing_front_plate"):
        d = drive(core, list(means[state]), 30)
        fields = command_fields(
            task.states[d.selected_index].controller, task.state_names[d.selected_index]
        )
        assert fields["controller"] == task.states[d.selected_index].controller.name
        seqs.append(d.sequence)
    assert seqs == sorted(seqs) and len(set(seqs)) == 3
    assert hold_fields("x")["hand_inflation"] < 0  # HOLD keeps the grasp


def test_parameters_validated_with_names():
    params = {"task": "drawer_opening", "method": "reactive"}
    p = read_parameters(lambda k, d: params.get(k, d), "/supervisor/")
    assert p.task_file.endswith("drawer_opening.yaml")
    assert p.filter_rate == 0.0  # one update per sample unless asked
    for bad, needle in [
        ({"method": "random"}, "/supervisor/method"),
        ({"task": "no_such_task"}, "/supervisor/task"),
        ({"tool_mass": -1.0}, "/supervisor/tool_mass"),
        ({"tool_com": [0, 0]}, "/supervisor/tool_com"),
        ({"lockstep": "yes"}, "/supervisor/lockstep"),
        ({"tare_samples": 2.5}, "/supervisor/tare_samples"),
        ({"filter_rate": -30.0}, "/supervisor/filter_rate"),
    ]:
        merged = {**params, **bad}
        with pytest.raises(ParameterError, match=needle):
            read_parameters(lambda k, d, m=merged: m.get(k, d), "/supervisor/")
