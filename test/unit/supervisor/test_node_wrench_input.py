"""The supervisor node's wrench input filters each sample stamp once, in lockstep or not.

The simulator repeats its t = 0 samples until every lockstep node has acked, and bags of it hold
the repeats. A supervisor replaying such a bag outside lockstep tared over the copies; here the
node's callback is driven directly (no ROS master: the publishing and the clock are stubbed)."""

import threading
from unittest import mock

import numpy as np
import pytest

rospy = pytest.importorskip("rospy")
node_module = pytest.importorskip("online_behavior_selection.supervisor.node")

from online_behavior_selection.supervisor.params import read_parameters  # noqa: E402
from online_behavior_selection.supervisor.wrench_processing import (  # noqa: E402
    CycleAverager,
    WrenchPreprocessor,
)

TARE = 3
START = np.array([6.0, 0.0, 0.0, 0.0, 0.0, 0.0])  # the simulator's t = 0 reading
SETTLED = np.array([0.1, 0.0, 0.0, 0.0, 0.0, 0.0])


def _node(lockstep=False, wrench_type="stamped", sim_time=True):
    values = {"lockstep": lockstep, "wrench_type": wrench_type, "tare_samples": TARE}
    n = node_module.SupervisorNode.__new__(node_module.SupervisorNode)
    n.params = read_parameters(lambda key, default: values.get(key, default))
    n.wrench_proc = WrenchPreprocessor(0.0, (0, 0, 0), (0, 0, 0), 0.0, TARE, 1000.0)
    n.cycle = CycleAverager(0.0)
    n.core = mock.Mock()
    n._lock = threading.Lock()
    n._R_base_tool = np.eye(3)
    n._poses = [(rospy.Time(0), np.eye(3))]
    n._pose_at = lambda _stamp: np.eye(3)
    n._last, n._received = {}, {"wrench": 0}
    n._update_seconds = []
    n._filtered_stamp = n._wrench_done_stamp = n._image_pending_stamp = None
    n._sim_time = sim_time  # a replay (replay.launch) and the simulator run on sim time
    n._last_decision = None
    n.lockstep = mock.Mock(acks_steps=False)  # no acks published (LockstepClient)
    n._sample_time = lambda _stamp: 0.0
    n._reject = mock.Mock()
    n._publish_wrench, n._publish_decision, n._publish_hold = mock.Mock(), mock.Mock(), mock.Mock()
    return n


def _stamped(t_ns, reading):
    from geometry_msgs.msg import WrenchStamped

    msg = WrenchStamped()
    msg.header.stamp = rospy.Time(0, 0) + rospy.Duration(0, t_ns)
    f, tq = msg.wrench.force, msg.wrench.torque
    f.x, f.y, f.z, tq.x, tq.y, tq.z = (float(v) for v in reading)
    return msg


def _start_then_settle(n, repeats=20, settled=10):
    """`repeats` copies of the t = 0 sample (stamp zero, as the simulator stamps its t = 0 and
    the test bags hold them), then `settled` samples 2 ms apart."""
    seen = []
    process = n.wrench_proc.process
    n.wrench_proc.process = lambda raw, R, t: seen.append(t) or process(raw, R, t)
    for _ in range(repeats):
        n._on_wrench(_stamped(0, START))
    for i in range(1, settled + 1):
        n._on_wrench(_stamped(i * 2_000_000, SETTLED))
    return seen


@pytest.mark.parametrize("lockstep", [False, True])
def test_repeated_t0_samples_are_filtered_once(lockstep):
    n = _node(lockstep)
    seen = _start_then_settle(n)
    assert seen == pytest.approx([i * 0.002 for i in range(11)])
    # the tare is over the t = 0 reading once and two settled ones, not over 3 copies of t = 0
    offset = n.wrench_proc._offset
    assert offset[0] == pytest.approx((START[0] + 2 * SETTLED[0]) / 3)
    env = np.asarray(n._publish_wrench.call_args[0][0])
    assert abs(env[0]) < 2.0


def test_receipt_stamps_outside_lockstep_are_not_deduplicated():
    """An unstamped stream is stamped on receipt; two readings at one clock tick are two."""
    from geometry_msgs.msg import Wrench

    n = _node(lockstep=False, wrench_type="wrench", sim_time=False)
    with mock.patch.object(rospy.Time, "now", return_value=rospy.Time(5, 0)):
        for _ in range(TARE + 2):
            msg = Wrench()
            msg.force.x = 1.0
            n._on_wrench(msg)
    assert n._publish_wrench.call_count == 2  # TARE samples tared over, then two published


def test_zero_stamps_on_the_wall_clock_are_receipt_stamps():
    """Off sim time a zero stamp means "not stamped": each such sample is stamped on receipt
    and filtered, not taken for a repeat of the one before."""
    n = _node(lockstep=False, sim_time=False)
    ticks = iter(rospy.Time(5, i * 2_000_000) for i in range(100))
    with mock.patch.object(rospy.Time, "now", side_effect=lambda: next(ticks)):
        for _ in range(TARE + 2):
            n._on_wrench(_stamped(0, SETTLED))
    assert n._publish_wrench.call_count == 2
