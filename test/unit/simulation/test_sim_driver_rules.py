"""wam_node's streaming rules: first message ignored, hold after 0.3 s, bad commands refused."""

import math

import numpy as np

from online_behavior_selection.simulation.driver_rules import DriverRules

DT = 0.002


def run(rules, q, t0, t1, commands):
    """Step rules from t0 to t1 with commands {step index: velocities}; returns (q, t)."""
    t = t0
    k = 0
    while t < t1 - 1e-9:
        if k in commands:
            rules.joint_velocity(t, q, commands[k])
        q_ref, _, _ = rules.reference(t, q, DT)
        q = q_ref  # an ideal servo
        t += DT
        k += 1
    return q, t


def test_first_message_only_switches_the_stream_on():
    rules = DriverRules(7, 1.5, 0.5, np.zeros(7))
    q = np.zeros(7)
    rules.joint_velocity(0.0, q, [0.5] * 7)
    q_ref, qd_ref, free = rules.reference(0.0, q, DT)
    assert np.allclose(q_ref, 0.0) and np.allclose(qd_ref, 0.0) and not free
    assert rules.counts["first_ignored"] == 1
    rules.joint_velocity(0.002, q, [0.5] * 7)
    q_ref, qd_ref, _ = rules.reference(0.002, q, DT)
    assert np.allclose(qd_ref, 0.5) and np.allclose(q_ref, 0.5 * DT)


def test_stream_moves_at_the_commanded_velocity_and_holds_after_timeout():
    rules = DriverRules(7, 1.5, 0.5, np.zeros(7))
    v = [0.1, -0.2, 0.3, 0.0, 0.05, -0.05, 0.2]
    commands = {k: v for k in range(0, 500, 5)}  # 100 Hz for 1 s
    q, t = run(rules, np.zeros(7), 0.0, 1.0, commands)
    # the first message was ignored: 0.99 s of motion at v
    assert np.allclose(q, np.array(v) * 0.99, atol=0.011)
    # no command since t = 0.99: keeps moving until 0.3 s have passed, then holds
    q_hold, t = run(rules, q, t, t + 0.29, {})
    assert rules.mode == "stream"
    q_late, _ = run(rules, q_hold, t, t + 0.5, {})
    assert rules.mode == "hold"
    assert np.allclose(q_late, q_hold, atol=np.abs(v).max() * 0.02)
    # after the hold, the next message is again a first one
    before = rules.counts["first_ignored"]
    rules.joint_velocity(5.0, q_late, v)
    assert rules.counts["first_ignored"] == before + 1


def test_bad_commands_are_ignored_and_counted():
    rules = DriverRules(7, 1.5, 0.5, np.zeros(7))
    q = np.zeros(7)
    rules.joint_velocity(0.0, q, [0.1] * 7)
    assert rules.joint_velocity(0.002, q, [0.1] * 6) is not None
    assert rules.joint_velocity(0.004, q, [0.1] * 6 + [math.nan]) is not None
    assert rules.joint_velocity(0.006, q, [math.inf] + [0.1] * 6) is not None
    assert rules.counts["bad_length"] == 1 and rules.counts["not_finite"] == 2
    _, qd_ref, _ = rules.reference(0.006, q, DT)
    assert np.allclose(qd_ref, 0.0)  # nothing bad was applied


def test_velocity_is_clamped_to_the_limit():
    rules = DriverRules(7, 1.5, 0.5, np.zeros(7))
    q = np.zeros(7)
    rules.joint_velocity(0.0, q, [0.0] * 7)
    rules.joint_velocity(0.002, q, [3.0] + [0.0] * 6)
    _, qd_ref, _ = rules.reference(0.002, q, DT)
    assert qd_ref[0] == 1.5 and rules.counts["clamped"] == 1


def test_joint_move_reaches_target_and_holds():
    rules = DriverRules(7, 1.5, 0.5, np.zeros(7))
    target = [0.5, -0.25, 0, 0, 0, 0, 0.1]
    rules.joint_move(0.0, np.zeros(7), target)
    q, t = np.zeros(7), 0.0
    for _ in range(int(1.2 / DT)):
        q, qd, _ = rules.reference(t, q, DT)
        assert np.all(np.abs(qd) <= 0.5 * math.pi / 2 + 1e-9)
        t += DT
    assert np.allclose(q, target) and rules.mode == "hold"
    rules.hold(q, False)
    _, _, free = rules.reference(t, q, DT)
    assert free
