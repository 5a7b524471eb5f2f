"""Fitting the FT models to recorded wrenches (supervisor/ft_fit/) on synthetic bags."""

import pathlib
import shutil

import numpy as np
import pytest
from rosbags.rosbag1 import Writer
from rosbags.typesys import Stores, get_typestore

from online_behavior_selection.supervisor import ft_fit
from online_behavior_selection.supervisor.task_spec import load_task
from online_behavior_selection.supervisor.wrench_processing import GRAVITY_BASE, WrenchPreprocessor

TASKS = pathlib.Path(__file__).resolve().parents[3] / "config" / "tasks"
STORE = get_typestore(Stores.ROS1_NOETIC)
MASS, COM = 0.786, np.array([0.009, -0.006, 0.072])
BIAS = np.array([1.0, -2.0, 3.0, 0.1, -0.2, 0.05])


def _rot_y(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def _quat_y(a):
    return (0.0, np.sin(a / 2), 0.0, np.cos(a / 2))


def _write_bag(path, segments, rng, opening=None, disturbances=()):
    """segments: [(phase, seconds, env wrench)] at 500 Hz; the tool pitches slowly so that the
    tool's weight moves between the axes. Raw reading = env + weight + bias (+ noise)."""
    T = STORE.types
    wstamped, pose_t = T["geometry_msgs/msg/WrenchStamped"], T["geometry_msgs/msg/PoseStamped"]
    header, stamp_t = T["std_msgs/msg/Header"], T["builtin_interfaces/msg/Time"]
    with Writer(path) as w:
        cw = w.add_connection("/fts/wrench_stamped", wstamped.__msgtype__, typestore=STORE)
        cp = w.add_connection("/wam/pose", pose_t.__msgtype__, typestore=STORE)
        cs = w.add_connection("/sim/ground_truth/phase", "std_msgs/msg/String", typestore=STORE)
        cf = w.add_connection(
            "/sim/ground_truth/drawer_opening", "std_msgs/msg/Float64", typestore=STORE
        )
        cd = w.add_connection("/sim/disturbances", "std_msgs/msg/String", typestore=STORE)
        pending = sorted(disturbances)
        i = 0
        for phase, seconds, env in segments:
            for _ in range(int(round(seconds * 500))):
                i += 1
                t_ns = i * 2_000_000
                a = 0.3 * np.sin(i * 0.002)
                R = _rot_y(a)
                f_g = MASS * (R.T @ GRAVITY_BASE)
                load = np.concatenate([f_g, np.cross(COM, f_g)])
                # the preprocessor moves torque to the tool origin: put env there as the sensor
                # would read it at its own origin (sensor_to_tool = 0 here)
                raw = np.asarray(env, float) + load + BIAS + rng.normal(0, 0.01, 6)
                st = stamp_t(sec=t_ns // 10**9, nanosec=t_ns % 10**9)
                h = header(seq=i, stamp=st, frame_id="")
                x, y, z, qw = _quat_y(a)
                pose = pose_t(
                    header=h,
                    pose=T["geometry_msgs/msg/Pose"](
                        position=T["geometry_msgs/msg/Point"](x=0.0, y=0.0, z=0.0),
                        orientation=T["geometry_msgs/msg/Quaternion"](x=x, y=y, z=z, w=qw),
                    ),
                )
                vec = T["geometry_msgs/msg/Vector3"]
                wr = wstamped(
                    header=h,
                    wrench=T["geometry_msgs/msg/Wrench"](
                        force=vec(x=raw[0], y=raw[1], z=raw[2]),
                        torque=vec(x=raw[3], y=raw[4], z=raw[5]),
                    ),
                )
                w.write(cp, t_ns, STORE.serialize_ros1(pose, pose_t.__msgtype__))
                w.write(cw, t_ns, STORE.serialize_ros1(wr, wstamped.__msgtype__))
                if i % 10 == 1:
                    msg = T["std_msgs/msg/String"](data=phase)
                    w.write(cs, t_ns, STORE.serialize_ros1(msg, "std_msgs/msg/String"))
                    value = opening(i * 0.002) if opening else 0.0
                    fm = T["std_msgs/msg/Float64"](data=value)
                    w.write(cf, t_ns, STORE.serialize_ros1(fm, "std_msgs/msg/Float64"))
                while pending and pending[0][0] <= i * 0.002:
                    _, text = pending.pop(0)
                    dm = T["std_msgs/msg/String"](data=text)
                    w.write(cd, t_ns, STORE.serialize_ros1(dm, "std_msgs/msg/String"))


def _pre():
    return WrenchPreprocessor(MASS, COM, (0, 0, 0), 0.0, 50)


FREE = [0.0] * 6
PLATE = [0.0, 0.0, -3.0, 0.0, 0.0, 0.0]
HANDLE = [-5.0, 0.0, 2.0, 0.0, -0.1, 0.0]


@pytest.fixture(scope="module")
def drawer_bag(tmp_path_factory):
    path = tmp_path_factory.mktemp("bags") / "drawer.bag"
    segments = [
        ("free_space", 1.0, FREE),
        ("pregrasp", 1.0, FREE),
        ("front_plate_contact", 1.0, PLATE),
        # the fingers press the bar while the truth still says front_plate_contact
        ("front_plate_contact", 0.5, HANDLE),
        ("handle_grasped", 1.0, HANDLE),
        ("front_plate_contact", 0.5, HANDLE),  # the truth chatters while the hand pulls
        ("drawer_open", 1.0, [-5.0, 0.0, 6.0, 0.0, 0.0, 0.0]),
    ]
    _write_bag(path, segments, np.random.default_rng(1), opening=lambda t: 0.3 if t > 5.0 else 0.1)
    return path


def test_compensation_recovers_the_environment_wrench(drawer_bag):
    rec = ft_fit.read_bag(drawer_bag, _pre(), {})
    assert rec.skipped["taring"] == 50
    free = np.array([s == "free_space" for s in rec.states])
    # the tool pitches by up to 0.3 rad: without compensation Fx would swing by ~2.3 N
    assert np.all(np.abs(rec.wrenches[free].mean(axis=0)) < 0.01)
    plate = np.array([s == "front_plate_contact" for s in rec.states])
    assert rec.wrenches[plate][:400, 2].mean() == pytest.approx(-3.0, abs=0.02)
    assert [name for _, name in rec.onsets][:3] == ["free_space", "pregrasp", "front_plate_contact"]


def test_plain_truth_labels_fit_means_and_floored_stds(drawer_bag):
    rec = ft_fit.read_bag(drawer_bag, _pre(), {})
    names = ["free_space", "pregrasp", "front_plate_contact", "handle_grasped", "drawer_open"]
    fits, counts = ft_fit.fit_states([rec], names, min_std=(0.1,) * 3 + (0.01,) * 3)
    by = {f.name: f for f in fits}
    assert by["handle_grasped"].mean == pytest.approx(HANDLE, abs=0.02)
    assert np.all(by["free_space"].std >= [0.1] * 3 + [0.01] * 3)  # 0.01 N noise, floored
    # the truth's front_plate_contact holds the plate push and the hand on the bar
    assert by["front_plate_contact"].mean[0] == pytest.approx(-2.5, abs=0.05)
    assert counts["pregrasp"] == 500


def test_label_rules_lead_persist_above_pool_settle(drawer_bag):
    rec = ft_fit.read_bag(
        drawer_bag, _pre(), {}, value_topics=("/sim/ground_truth/drawer_opening",)
    )
    rules = ft_fit.LabelRules(
        above={"drawer_open": ("/sim/ground_truth/drawer_opening", 0.29)},
        lead={"handle_grasped": 0.5},
        persist={"handle_grasped": ("front_plate_contact",)},
        settle=0.02,
        pool=(("free_space", "pregrasp"),),
    )
    names = ["free_space", "pregrasp", "front_plate_contact", "handle_grasped", "drawer_open"]
    fits, counts = ft_fit.fit_states([rec], names, rules=rules)
    by = {f.name: f for f in fits}
    assert by["front_plate_contact"].mean == pytest.approx(PLATE, abs=0.02)
    assert by["handle_grasped"].mean == pytest.approx(HANDLE, abs=0.02)
    # 0.5 s lead + 1 s truth + 0.5 s chatter, less the settle spans
    assert counts["handle_grasped"] == pytest.approx(250 + 500 + 250, abs=20)
    assert by["free_space"].mean == pytest.approx(by["pregrasp"].mean)
    assert by["free_space"].samples == counts["free_space"] + counts["pregrasp"]
    assert by["drawer_open"].mean[2] == pytest.approx(6.0, abs=0.05)
    labels = ft_fit.fit_labels(rec, rules)
    assert labels.count(None) > 0  # the settle spans


def test_skip_after_leaves_out_a_push(tmp_path):
    path = tmp_path / "push.bag"
    segments = [
        ("free_space", 1.0, FREE),
        ("free_space", 0.5, [0.0, 20.0, 0.0, 0.0, 0.0, 0.0]),
        ("free_space", 1.0, FREE),
    ]
    _write_bag(path, segments, np.random.default_rng(2), disturbances=[(1.0, "event 0: push_ee")])
    rec = ft_fit.read_bag(path, _pre(), {})
    plain, _ = ft_fit.fit_states([rec], ["free_space"])
    rules = ft_fit.LabelRules(skip_after={"push_ee": 0.6})
    skipped, counts = ft_fit.fit_states([rec], ["free_space"], rules=rules)
    assert plain[0].mean[1] > 3.0
    assert abs(skipped[0].mean[1]) < 0.01 and counts["free_space"] < 1000


def test_full_covariance_is_positive_definite_with_the_floor(drawer_bag):
    rec = ft_fit.read_bag(drawer_bag, _pre(), {})
    fits, _ = ft_fit.fit_states([rec], ["handle_grasped"], covariance="full")
    np.linalg.cholesky(fits[0].covariance)
    assert "covariance: [[" in ft_fit.ft_entry(fits[0])


def test_write_puts_the_fit_into_a_loadable_task_file(tmp_path, drawer_bag):
    task_file = tmp_path / "drawer_opening.yaml"
    shutil.copy(TASKS / "drawer_opening.yaml", task_file)
    rc = ft_fit.main(
        [
            "--task",
            str(task_file),
            str(drawer_bag),
            "--lead",
            "handle_grasped=0.5",
            "--pool",
            "free_space,pregrasp",
            "--states",
            "free_space",
            "pregrasp",
            "handle_grasped",
            "--write",
        ]
    )
    assert rc == 0
    text = task_file.read_text()
    original_marks = text.count("# fitted:")
    assert text.count(ft_fit.FIT_BLOCK) == 1
    assert "--lead handle_grasped=0.5" in _block(text)
    for state in ("free_space", "pregrasp", "handle_grasped"):
        assert _line_above_ft(text, state).startswith("# fitted:")
    by = {s.name: s for s in load_task(task_file).states}
    assert by["handle_grasped"].ft_mean[2] == pytest.approx(2.0, abs=0.3)
    original = {s.name: s for s in load_task(TASKS / "drawer_opening.yaml").states}
    assert np.allclose(by["drawer_open"].ft_mean, original["drawer_open"].ft_mean)
    # a second fit replaces the first one's entries and comments
    ft_fit.main(["--task", str(task_file), str(drawer_bag), "--states", "pregrasp", "--write"])
    text = task_file.read_text()
    assert text.count(ft_fit.FIT_BLOCK) == 1
    assert "--lead" not in _block(text) and "--states pregrasp" in _block(text)
    assert _line_above_ft(text, "pregrasp").startswith("# fitted:")
    assert text.count("# fitted:") == original_marks
    load_task(task_file)


def _block(text):
    lines = text.splitlines()
    start = lines.index(ft_fit.FIT_BLOCK)
    end = next(i for i in range(start + 1, len(lines)) if not lines[i].startswith("#   "))
    return " ".join(lines[start:end])


def _line_above_ft(text, state):
    lines = text.splitlines()
    i = lines.index(f"  - name: {state}")
    while not lines[i].strip().startswith("ft:"):
        i += 1
    return lines[i - 1].strip()


def test_bad_rule_arguments_are_refused(drawer_bag):
    with pytest.raises(SystemExit):
        ft_fit.main(["--task", "drawer_opening", str(drawer_bag), "--lead", "handle_grasped"])
    with pytest.raises(SystemExit):
        ft_fit.main(["--task", "drawer_opening", str(drawer_bag), "--pool", "nothing,free_space"])
