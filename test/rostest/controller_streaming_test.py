#!/usr/bin/env python3
"""rostest: the controller nodelet streams wam_msgs/RTJointVel (driver type name and MD5) and holds
(streams zeros) within one tick once joint states are older than ~joint_state_timeout.

A fake driver publishes /wam/joint_states and a zero /supervisor/wrench at 500 Hz; the test selects
an IMPEDANCE controller moving along the tool z (so that running and holding differ), stops the
joint states, and counts the non-zero commands that still arrive.
"""

import threading
import time
import unittest

import rospy
import rostest
from controller_fakes import FakeDriver, approach_command, joint_velocities
from online_behavior_selection.msg import ControllerCommand, ControllerState

RT_JOINT_VEL_MD5 = "9b1dee67c9ae4d5adf87be09d4bf02ef"


class StreamingTest(unittest.TestCase):
    def setUp(self):
        self.lock = threading.Lock()
        self.commands = []  # (monotonic receipt time, velocities)
        self.header = {}
        self.state = None
        self.rate = float(rospy.get_param("/controller/rate"))
        self.timeout = float(rospy.get_param("/controller/joint_state_timeout"))
        rospy.Subscriber("/wam/jnt_vel_cmd", rospy.AnyMsg, self.on_velocity, queue_size=1000)
        rospy.Subscriber("/controller/state", ControllerState, self.on_state, queue_size=10)
        self.command_pub = rospy.Publisher("/supervisor/command", ControllerCommand, queue_size=1)
        self.driver = FakeDriver(self.rate)
        self.driver.start()
        self.command_timer = rospy.Timer(rospy.Duration(0.1), self.send_command)

    def send_command(self, _event):
        self.command_pub.publish(approach_command(0.02))

    def on_velocity(self, msg):
        velocities = joint_velocities(msg)
        with self.lock:
            self.commands.append((time.monotonic(), velocities))
            self.header = dict(msg._connection_header)

    def on_state(self, msg):
        self.state = msg

    def wait_for(self, predicate, seconds, what):
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline and not rospy.is_shutdown():
            if predicate():
                return
            time.sleep(0.01)
        self.fail(f"timed out after {seconds} s waiting for {what}; last state: {self.state}")

    def moving(self):
        with self.lock:
            return bool(self.commands) and any(abs(v) > 1e-6 for v in self.commands[-1][1])

    def test_streams_driver_type_and_holds_on_stale_joint_states(self):
        self.wait_for(lambda: self.state is not None and not self.state.holding, 30.0, "running")
        self.wait_for(self.moving, 5.0, "non-zero joint velocities")
        self.assertEqual(self.header.get("type"), "wam_msgs/RTJointVel")
        self.assertEqual(self.header.get("md5sum"), RT_JOINT_VEL_MD5)
        self.assertIn(["/wam/jnt_vel_cmd", "wam_msgs/RTJointVel"], rospy.get_published_topics())
        with self.lock:
            self.assertEqual(len(self.commands[-1][1]), 7)
        time.sleep(2.0)
        with self.lock:
            recent = [t for t, _ in self.commands if t > self.commands[-1][0] - 2.0]
        measured_hz = (len(recent) - 1) / (recent[-1] - recent[0])
        rospy.loginfo("jnt_vel_cmd rate while running: %.1f Hz", measured_hz)
        # The exact rate is hztest's (controller_streaming_hz, 500 +- 10 Hz). This Python
        # subscriber only checks that the stream runs while the hold is tested: its callback
        # times jitter, and a fresh-clone CI run counted 459 Hz here while hztest
        # passed.
        self.assertGreaterEqual(measured_hz, 440.0)

        self.driver.enabled = False
        time.sleep(0.5)
        t_stop = self.driver.last_publish
        with self.lock:
            after = [(t, v) for t, v in self.commands if t > t_stop]
        moving_after = [t for t, v in after if any(abs(x) > 1e-6 for x in v)]
        first_zero = next(t for t, v in after if not any(abs(x) > 1e-6 for x in v))
        last_moving = max(moving_after) if moving_after else t_stop
        # Ticks are one period apart: the controller may still move for timeout * rate ticks
        # (the joint state is not stale yet) plus two periods (the bound evaluation/reliability.py
        # checks). The test times the driver's publish, not the nodelet's receipt, so TCPROS
        # delivery on a loaded machine adds a few ticks: ~transport_slack_ticks, a test parameter.
        slack = int(rospy.get_param("~transport_slack_ticks"))
        allowed = round(self.timeout * self.rate) + 2 + slack
        rospy.loginfo(
            "after the last joint state: %d non-zero commands (allowed %d), first zero after "
            "%.1f ms (timeout %.0f ms), %d commands in 0.5 s",
            len(moving_after),
            allowed,
            1e3 * (first_zero - t_stop),
            1e3 * self.timeout,
            len(after),
        )
        self.assertLessEqual(len(moving_after), allowed)
        self.assertGreaterEqual(len(moving_after), round(self.timeout * self.rate) // 2)
        self.assertTrue(all(t < first_zero for t in moving_after), "moved again while stale")
        self.assertLessEqual(last_moving, first_zero)
        self.assertGreater(len(after), 0.45 * self.rate, "streaming stopped while holding")
        self.wait_for(lambda: self.state.holding, 1.0, "holding in ~state")
        self.assertIn("joint_states stale", self.state.hold_reason)

        self.driver.enabled = True
        self.wait_for(self.moving, 2.0, "motion to resume with fresh joint states")
        self.wait_for(lambda: not self.state.holding, 2.0, "running again in ~state")

        # Bad input is rejected; once the last good sample is stale the arm holds, then resumes.
        for flag, reason in (("bad_wrench", "wrench stale"), ("bad_names", "joint_states stale")):
            setattr(self.driver, flag, True)
            self.wait_for(lambda: self.state.holding, 2.0, f"hold on {flag}")
            self.assertIn(reason, self.state.hold_reason)
            self.wait_for(lambda: not self.moving(), 1.0, f"zero velocities on {flag}")
            setattr(self.driver, flag, False)
            self.wait_for(self.moving, 2.0, f"motion to resume after {flag}")


if __name__ == "__main__":
    rospy.init_node("controller_streaming_test")
    rostest.rosrun("online_behavior_selection", "controller_streaming_hold", StreamingTest)
