#!/usr/bin/env python3
"""Short simulator episode with one injected fault (config/scenarios/faults/<~fault>.yaml):
the controller holds for the expected reason within the configured timeout plus two control
periods, the belief shows the stale input, nothing non-finite is commanded, and the controller
runs again once the input (or the restarted node) is back.

Where the controller cannot say why (it has no ticks without joint states, and does not exist while
unloaded), the hold is the joint velocity stream itself: it must stop or go to zero within the
timeout plus two control periods, and start again.

Parameters: ~fault (ft_silent | camera_silent | supervisor_killed | joint_states_silent |
nodelet_unloaded), ~transport_slack (s, default 0.002: the last sample reaches the controller
up to one step after it was measured).
"""

import itertools
import math
import re
import sys
import threading
import time
import unittest
from typing import NamedTuple

import rospy
from online_behavior_selection.msg import Belief, ControllerState, RTJointVel
from std_msgs.msg import String

FIRED = re.compile(r"t=([0-9.]+) s event \d+: (\w+)")
# the simulator's report that an asynchronous process fault has taken effect
DONE = re.compile(r"fault: t=([0-9.]+) s (killed|unloaded) ")
AGE = re.compile(r"\(([0-9.eE+-]+) s old\)")


class Fault(NamedTuple):
    action: str  # the scenario action that injects it
    holds: tuple  # hold reasons that count (prefixes)
    timeout_param: str  # the controller's timeout for the silenced input
    stale_belief: tuple | None  # (input the belief lists as stale, controller shown or None: any)
    stream_stops: bool = False  # the hold is the command stream stopping (or zero), not a reason
    from_effect: bool = False  # timed from when the fault took effect (DONE), not when it fired


# the controller's own staleness check, or the supervisor's HOLD for the same reason if its
# watchdog timer happens to fire first
WRENCH_HOLD = ("wrench stale", "HOLD selected: stale input: wrench")
FAULTS = {
    "ft_silent": Fault(
        "silence_topic", WRENCH_HOLD, "/controller/wrench_timeout", ("wrench", "hold")
    ),
    # IBVS needs images; the supervisor does not hold, it only drops the vision evidence
    "camera_silent": Fault(
        "silence_topic", ("images stale",), "/controller/image_timeout", ("image", None)
    ),
    # a killed supervisor: the wrench hold, or the respawned supervisor's own start-up HOLD if it
    # is back before the wrench timeout ran out (the simulator waits up to lockstep_timeout for
    # it); a killed supervisor publishes no belief at all
    "supervisor_killed": Fault(
        "kill_node", (*WRENCH_HOLD, "HOLD selected: "), "/controller/wrench_timeout", None
    ),
    # lockstep ticks once per joint state: no joint state, no tick, no command (a timer-driven
    # controller would hold "joint_states stale" after joint_state_timeout)
    "joint_states_silent": Fault(
        "silence_topic", (), "/controller/joint_state_timeout", None, stream_stops=True
    ),
    # an unloaded nodelet sends nothing from the moment it is gone (timeout 0); the manager's
    # unload service returns a few steps after the scenario called it, the simulation stepping on
    "nodelet_unloaded": Fault("unload_nodelet", (), "", None, stream_stops=True, from_effect=True),
}
WALL_LIMIT = 400.0  # s; the simulation runs far slower than real time on a loaded CI machine


class FaultInjection(unittest.TestCase):
    def setUp(self):
        self.fault = rospy.get_param("~fault")
        self.spec = FAULTS[self.fault]
        self.slack = float(rospy.get_param("~transport_slack", 0.002))
        self.lock = threading.Lock()
        self.fault_t = None
        self.effect_t = None
        self.states = []  # (stamp, holding, reason, finite)
        self.beliefs = []  # (stamp, stale, active, sum)
        self.commands = []  # (sim time received, max |joint velocity|)
        rospy.Subscriber("/wam/jnt_vel_cmd", rospy.AnyMsg, self._on_command, queue_size=2000)
        rospy.Subscriber("/sim/disturbances", String, self._on_disturbance, queue_size=50)
        rospy.Subscriber("/controller/state", ControllerState, self._on_state, queue_size=500)
        rospy.Subscriber("/supervisor/belief", Belief, self._on_belief, queue_size=500)

    def _on_disturbance(self, msg):
        m = FIRED.search(msg.data)
        if m and m.group(2) == self.spec.action:
            with self.lock:
                self.fault_t = float(m.group(1))
        m = DONE.search(msg.data)
        if m:
            with self.lock:
                self.effect_t = float(m.group(1))

    def _on_state(self, s):
        finite = all(math.isfinite(v) for v in s.joint_velocities)
        with self.lock:
            self.states.append((s.header.stamp.to_sec(), s.holding, s.hold_reason, finite))

    def _on_command(self, raw):
        msg = RTJointVel().deserialize(raw._buff)
        peak = max((abs(v) for v in msg.velocities), default=0.0)
        with self.lock:
            self.commands.append((rospy.get_time(), peak))

    def _stream_stop(self, t_f, period):
        """(stopped at, resumed at) of the first gap or zero run of commands after t_f."""
        stopped = None
        for (t0, _), (t1, v1) in itertools.pairwise(self.commands):
            if t1 < t_f:
                continue
            gap = t1 - t0 > 4 * period
            if stopped is None and (gap or v1 == 0.0):
                stopped = t0 if gap else t1
            if stopped is not None and t1 > stopped and v1 > 0.0:
                return stopped, t1
        return None

    def _on_belief(self, b):
        with self.lock:
            self.beliefs.append(
                (
                    b.header.stamp.to_sec(),
                    list(b.stale_inputs),
                    b.active_controller,
                    sum(b.probabilities),
                )
            )

    def _wait(self, what, predicate, deadline):
        while time.monotonic() < deadline and not rospy.is_shutdown():
            with self.lock:
                found = predicate()
            if found:
                return found
            time.sleep(0.05)
        self.fail(f"{self.fault}: no {what} within {WALL_LIMIT:.0f} s wall time")

    def test_hold_reason_timing_and_resumption(self):
        deadline = time.monotonic() + WALL_LIMIT
        rate = float(rospy.get_param("/controller/rate"))
        timeout = float(rospy.get_param(self.spec.timeout_param)) if self.spec.timeout_param else 0
        t_f = self._wait("fault", lambda: self.fault_t, deadline)
        if self.spec.stream_stops:
            t_ref = t_f
            if self.spec.from_effect:
                t_ref = self._wait("report the fault took effect", lambda: self.effect_t, deadline)
            self._check_stream_stop(t_f, t_ref, timeout, rate, deadline)
            return

        def hold():
            return next(
                (
                    s
                    for s in self.states
                    if s[0] >= t_f and s[1] and s[2].startswith(self.spec.holds)
                ),
                None,
            )

        held = self._wait(f"{self.spec.holds[0]!r} hold", hold, deadline)
        latency = held[0] - t_f
        allowed = timeout + 2.0 / rate + self.slack
        rospy.loginfo(f"{self.fault}: fault at {t_f:.3f} s, hold after {latency * 1e3:.1f} ms")
        age = AGE.search(held[2])
        if age:
            # the controller's own check: the last wrench it received was this old when it held
            # (the fault time itself is only when the scenario fired, not the last sample)
            age = float(age.group(1))
            self.assertLessEqual(age, allowed, f"held with the input {age:.4f} s old")
            self.assertGreaterEqual(age, timeout, "held before the timeout ran out")
        else:  # the (restarted) supervisor's HOLD: before the timeout would have held anyway
            self.assertLessEqual(latency, allowed, f"held {latency:.4f} s after the fault")

        def stale_belief():
            stale, shown = self.spec.stale_belief
            return next(
                (
                    b
                    for b in self.beliefs
                    if b[0] >= t_f and stale in b[1] and shown in (None, b[2])
                ),
                None,
            )

        if self.spec.stale_belief is not None:
            self._wait("belief listing the stale input", stale_belief, deadline)

        def resumed():
            return next((s for s in self.states if s[0] > held[0] and not s[1]), None)

        again = self._wait("controller running again", resumed, deadline)
        rospy.loginfo(f"{self.fault}: running again {again[0] - t_f:.3f} s after the fault")
        if self.fault == "supervisor_killed":
            fresh = self._wait(
                "belief of the restarted supervisor",
                lambda: next((b for b in self.beliefs if b[0] > held[0]), None),
                deadline,
            )
            self.assertAlmostEqual(fresh[3], 1.0, places=6)
        self._assert_outputs_sound()

    def _assert_outputs_sound(self):
        with self.lock:
            self.assertTrue(all(s[3] for s in self.states), "non-finite joint velocities")
            for b in self.beliefs:
                self.assertAlmostEqual(b[3], 1.0, places=6)

    def _check_stream_stop(self, t_f, t_ref, timeout, rate, deadline):
        """The stream stops within timeout + 2 periods of t_ref (the fault, or its effect)."""
        gap = self._wait(
            "stop and restart of the command stream",
            lambda: self._stream_stop(t_f, 1.0 / rate),
            deadline,
        )
        stopped, resumed = gap
        allowed = timeout + 2.0 / rate + self.slack
        rospy.loginfo(
            f"{self.fault}: fault at {t_f:.3f} s (effect {t_ref:.3f} s), commands stopped at "
            f"{stopped:.3f} s, moving again at {resumed:.3f} s"
        )
        self.assertLessEqual(stopped - t_ref, allowed, "commands went on after the fault")

        def running():
            return next((s for s in self.states if s[0] >= resumed and not s[1]), None)

        self._wait("controller running again", running, deadline)
        self._assert_outputs_sound()


if __name__ == "__main__":
    import rostest

    rospy.init_node("fault_injection_test")
    rostest.rosrun("online_behavior_selection", "fault_injection", FaultInjection, sys.argv)
