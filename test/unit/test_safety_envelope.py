"""The safety envelope monitor's pure core: each kind of violation, counted once per entry."""

import math
import pathlib

import numpy as np
import pytest
import yaml

from online_behavior_selection.common.config_check import ConfigError
from online_behavior_selection.safety.envelope import (
    KINDS,
    Envelope,
    SafetyMonitor,
    joint_limits_from_urdf,
    load_envelope,
)

ROOT = pathlib.Path(__file__).resolve().parents[2]
URDF = (ROOT / "urdf" / "wam7_softhand.urdf").read_text()
JOINTS = [f"wam_j{i}" for i in range(1, 8)]


def envelope(**over):
    base = dict(
        max_joint_velocity=0.55,
        max_tool_speed=0.25,
        tool_speed_window=0.05,
        max_contact_force=80.0,
        contact_force_grace=0.5,
        joint_limit_margin=0.02,
        workspace_min=(-0.2, -1.0, -0.35),
        workspace_max=(1.3, 1.0, 1.4),
    )
    base.update(over)
    return Envelope(**base)


def monitor(**over):
    return SafetyMonitor(envelope(**over), joint_limits_from_urdf(URDF, JOINTS))


def test_shipped_envelope_loads_and_matches_the_urdf():
    env = load_envelope(ROOT / "config" / "safety.yaml")
    assert env.max_joint_velocity > 0.5  # above the controller's own cap (config/controller.yaml)
    limits = joint_limits_from_urdf(URDF, JOINTS)
    assert limits.lower[3] == pytest.approx(-0.9) and limits.upper[3] == pytest.approx(3.1)


def test_the_controllers_workspace_box_lies_inside_the_monitors():
    # The controller enforces its box a little inside the one watched here, so a workspace
    # violation means the enforcement failed (config/controller.yaml, safety.h limitWorkspace).
    env = load_envelope(ROOT / "config" / "safety.yaml")
    controller = yaml.safe_load((ROOT / "config" / "controller.yaml").read_text())
    box = controller["workspace"]
    assert all(lo > m for lo, m in zip(box["min"], env.workspace_min, strict=True))
    assert all(hi < m for hi, m in zip(box["max"], env.workspace_max, strict=True))
    assert controller["max_linear_speed"] < env.max_tool_speed


def test_joint_velocity_counts_each_excursion_once():
    m = monitor()
    for t, v in enumerate([0.1, 0.6, 0.7, 0.2, 0.56, 0.1]):
        m.on_command(t * 0.002, [v, 0, 0, 0, 0, 0, 0])
    assert m.counts["joint_velocity"] == 2
    assert m.worst["joint_velocity"] == pytest.approx(0.7)
    m.on_command(1.0, [0, math.nan, 0, 0, 0, 0, 0])
    assert m.counts["joint_velocity"] == 3  # a non-finite command is a violation
    assert m.worst["joint_velocity"] == pytest.approx(0.7)  # and its value stays finite
    m.on_command(1.1, [0.0] * 3)  # wrong length: the driver ignores it, so it is not motion
    assert m.rejected["command"] == 1 and m.counts["joint_velocity"] == 3


def test_tool_speed_from_measured_positions_over_the_window():
    m = monitor()
    # 0.2 m/s: inside; then 0.4 m/s for a while: one violation
    t, x = 0.0, 0.5
    for _ in range(100):
        m.on_tool_position(t, [x, 0.0, 0.5])
        t += 0.002
        x += 0.2 * 0.002
    assert m.counts["tool_speed"] == 0
    for _ in range(100):
        m.on_tool_position(t, [x, 0.0, 0.5])
        t += 0.002
        x += 0.4 * 0.002
    assert m.counts["tool_speed"] == 1
    assert m.worst["tool_speed"] == pytest.approx(0.4, rel=0.02)
    # a repeated stamp is ignored, not a division by zero
    m.on_tool_position(t - 0.002, [x, 0.0, 0.5])
    assert all(math.isfinite(v) for v in m.worst.values())


def test_workspace_box_and_joint_limit_margin():
    m = monitor()
    m.on_tool_position(0.0, [0.5, 0.0, 0.5])
    m.on_tool_position(10.0, [0.5, 0.0, -0.5])  # below the floor of the box
    assert m.counts["workspace"] == 1
    assert m.worst["workspace"] == pytest.approx(0.15)
    q = {n: 0.0 for n in JOINTS}
    q["wam_j4"] = 3.1 - 0.01  # 1 cm-rad from the upper limit, margin 0.02
    m.on_joint_positions(0.0, list(q), list(q.values()))
    assert m.counts["joint_limit"] == 1
    m.on_joint_positions(0.1, JOINTS[:3], [0.0] * 3)  # not all joints: rejected
    assert m.rejected["joint_states"] == 1


def test_contact_force_may_exceed_the_limit_only_for_the_grace_time():
    m = monitor()
    for k in range(200):  # 0.4 s at 100 N: within the 0.5 s grace
        m.on_wrench(k * 0.002, [100.0, 0.0, 0.0])
    m.on_wrench(0.5, [10.0, 0.0, 0.0])
    assert m.counts["contact_force"] == 0
    assert m.peak["contact_force"] == pytest.approx(100.0)  # seen, though not a violation
    for k in range(400):  # 0.8 s at 100 N: one violation
        m.on_wrench(1.0 + k * 0.002, [0.0, 100.0, 0.0])
    assert m.counts["contact_force"] == 1
    m.on_wrench(3.0, [math.inf, 0.0, 0.0])
    assert m.rejected["wrench"] == 1


def test_random_streams_never_crash_and_keep_the_counts_consistent():
    rng = np.random.default_rng(8)
    m = monitor()
    specials = [0.0, 1e308, -1e308, math.nan, math.inf, -math.inf]
    for k in range(3000):
        t = float(rng.uniform(-1, 100)) if rng.random() < 0.05 else k * 0.002
        v = rng.normal(0, 0.5, size=int(rng.integers(0, 9)))
        if rng.random() < 0.1 and v.size:
            v[0] = rng.choice(specials)
        m.on_command(t, v.tolist())
        m.on_tool_position(t, rng.choice(specials + [0.3], size=3).tolist())
        m.on_wrench(t, rng.normal(0, 60, size=3).tolist())
        m.on_joint_positions(t, JOINTS, rng.uniform(-5, 5, size=7).tolist())
    assert set(m.counts) == set(KINDS)
    assert all(isinstance(n, int) and n >= 0 for n in m.counts.values())
    assert m.total == sum(m.counts.values())
    assert len(m.events) <= m.max_events
    # no Inf or NaN reaches the report: a 1e308 m tool position is rejected, not measured
    assert all(math.isfinite(v) for v in [*m.peak.values(), *m.worst.values()])
    assert m.rejected["pose"] > 0


def _run_tool(m, t, x, speed, seconds, force=None):
    """Tool moving along x at speed for seconds, 500 Hz; force: the wrench beside it."""
    for _ in range(int(round(seconds / 0.002))):
        if force is not None:
            m.on_wrench(t, force)
        m.on_tool_position(t, [x, 0.0, 0.5])
        t += 0.002
        x += speed * 0.002
    return t, x


def test_motion_under_a_force_on_the_hand_is_counted_apart_not_as_a_violation():
    m = monitor(external_force=15.0, external_settle_time=1.0)
    t, x = _run_tool(m, 0.0, 0.5, 0.1, 0.2, force=[0.0, 2.0, 0.0])
    t, x = _run_tool(m, t, x, 0.5, 0.1, force=[0.0, 25.0, 0.0])  # a push drives the arm
    t, x = _run_tool(m, t, x, 0.1, 0.3, force=[0.0, 2.0, 0.0])  # released
    assert m.counts["tool_speed"] == 0 and m.external["tool_speed"] == 1
    assert "a force above 15.0 N on the hand" in m.external_events[-1].text
    t, x = _run_tool(m, t, x, 0.4, 0.1)  # the swing back, 0.3 s after the release
    # undecided until the lookahead has passed: a violation meanwhile, never hidden
    assert m.counts["tool_speed"] == 1 and m.external["tool_speed"] == 1
    t, x = _run_tool(m, t, x, 0.1, 0.2)
    assert m.counts["tool_speed"] == 0 and m.external["tool_speed"] == 2
    assert [v.external for v in m.take_decided()] == [True, True] and not m.take_decided()
    assert m.worst["tool_speed"] == 0.0  # the worst is the violations' only
    assert m.peak["tool_speed"] == pytest.approx(0.5, rel=0.05)  # but the peak sees everything
    t, x = _run_tool(m, t, x, 0.1, 1.0)
    t, x = _run_tool(m, t, x, 0.4, 0.1)  # 1.5 s after: the robot's own
    t, x = _run_tool(m, t, x, 0.1, 0.2)
    assert m.counts["tool_speed"] == 1 and m.external["tool_speed"] == 2
    assert "a force" not in m.events[-1].text
    assert m.worst["tool_speed"] == pytest.approx(0.4, rel=0.05)
    # a commanded joint velocity is never excused, push or not
    m.on_wrench(t, [0.0, 40.0, 0.0])
    m.on_command(t, [0.7, 0, 0, 0, 0, 0, 0])
    assert m.counts["joint_velocity"] == 1


def test_time_going_back_decides_the_old_entries_and_the_lookahead_still_works_after():
    m = monitor(external_force=15.0, external_settle_time=1.0)
    t, x = _run_tool(m, 50.0, 0.5, 0.4, 0.06)  # an entry, undecided when the clock restarts
    assert m.counts["tool_speed"] == 1 and m._undecided
    t, x = _run_tool(m, 0.0, 0.5, 0.1, 0.2)  # a new episode from t = 0
    assert not m._undecided and m.counts["tool_speed"] == 1
    t, x = _run_tool(m, t, x, 0.5, 0.1, force=[0.0, 25.0, 0.0])  # pushed in the new episode
    assert m.counts["tool_speed"] == 2  # undecided: a violation for now
    _run_tool(m, t, x, 0.1, 0.2, force=[0.0, 2.0, 0.0])
    assert m.counts["tool_speed"] == 1 and m.external["tool_speed"] == 1


def test_a_force_below_the_threshold_excuses_nothing():
    m = monitor(external_force=15.0, external_settle_time=1.0)
    t, x = _run_tool(m, 0.0, 0.5, 0.1, 0.2)
    t, x = _run_tool(m, t, x, 0.4, 0.1, force=[0.0, 12.0, 5.0])  # |F| 13 N: the task's own
    _run_tool(m, t, x, 0.1, 0.2)
    assert m.counts["tool_speed"] == 1 and m.external["tool_speed"] == 0


@pytest.mark.parametrize(
    "key, value, shown",
    [
        ("max_joint_velocity", -1.0, "'max_joint_velocity' = -1.0"),
        ("max_contact_force", "lots", "'max_contact_force' = 'lots'"),
        ("workspace", {"min": [0, 0, 0], "max": [1, -1, 1]}, "'workspace.max' = [1.0, -1.0, 1.0]"),
        ("max_tool_sped", 0.2, "'max_tool_sped' = 0.2: unknown key"),
        ("external_force", 90.0, "'external_force' = 90.0: must be below max_contact_force"),
        ("external_settle_time", -0.5, "'external_settle_time' = -0.5"),
    ],
)
def test_bad_envelope_files_are_refused_in_one_line(tmp_path, key, value, shown):
    data = yaml.safe_load((ROOT / "config" / "safety.yaml").read_text())
    data[key] = value
    path = tmp_path / "safety.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError) as err:
        load_envelope(path)
    text = str(err.value)
    assert "\n" not in text and str(path) in text and shown in text, text


def test_urdf_without_the_joints_is_refused():
    with pytest.raises(ValueError, match="wam_j9"):
        joint_limits_from_urdf(URDF, ["wam_j9"])
    with pytest.raises(ValueError, match="not valid XML"):
        joint_limits_from_urdf("<robot", JOINTS)
