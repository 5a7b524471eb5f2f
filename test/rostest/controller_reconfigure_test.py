#!/usr/bin/env python3
"""rostest: the controller nodelet's live parameters (dynamic_reconfigure) on a running IMPEDANCE.

A fake driver holds the arm still and streams joint states and a zero wrench; the test commands an
IMPEDANCE moving along tool z. (a) Lowering max_joint_velocity below the joints' speed bounds
every joint velocity streamed after the reply, the controller still running; raising it back to
its start-up value restores the speed. (b) Raising it above its start-up value, and a zero
impedance damping (the start-up validation's "> 0"), are refused: the reply and the server keep
the previous values, the stream stays bounded, and the refusal is on /diagnostics and in the log
with the parameter's name.
"""

import threading
import time
import unittest

import rospy
import rostest
from controller_fakes import FakeDriver, approach_command, joint_velocities
from diagnostic_msgs.msg import DiagnosticArray
from dynamic_reconfigure.client import Client
from online_behavior_selection.msg import ControllerCommand, ControllerState
from rosgraph_msgs.msg import Log

SPEED = 0.1  # m/s along tool z: below the tool-speed cap (0.15), so the joint cap is what binds


class ReconfigureTest(unittest.TestCase):
    def setUp(self):
        self.lock = threading.Lock()
        self.commands = []  # (monotonic receipt time, max |joint velocity|)
        self.state = None
        self.diagnostics = {}
        self.errors = []
        self.start_cap = float(rospy.get_param("/controller/max_joint_velocity"))
        rospy.Subscriber("/wam/jnt_vel_cmd", rospy.AnyMsg, self.on_velocity, queue_size=1000)
        rospy.Subscriber("/controller/state", ControllerState, self.on_state, queue_size=10)
        rospy.Subscriber("/diagnostics", DiagnosticArray, self.on_diagnostics, queue_size=10)
        rospy.Subscriber("/rosout", Log, self.on_log, queue_size=100)
        self.command_pub = rospy.Publisher("/supervisor/command", ControllerCommand, queue_size=1)
        self.driver = FakeDriver(float(rospy.get_param("~driver_rate")))
        self.driver.start()
        self.command_timer = rospy.Timer(rospy.Duration(0.1), self.send_command)
        self.client = Client("/controller", timeout=30.0)

    def send_command(self, _event):
        self.command_pub.publish(approach_command(SPEED))

    def on_velocity(self, msg):
        velocities = joint_velocities(msg)
        with self.lock:
            self.commands.append((time.monotonic(), max(abs(v) for v in velocities)))

    def on_state(self, msg):
        self.state = msg

    def on_diagnostics(self, msg):
        for status in msg.status:
            if status.name.startswith("/controller"):
                with self.lock:
                    self.diagnostics = {kv.key: kv.value for kv in status.values}

    def on_log(self, msg):
        if "reconfigure refused" in msg.msg:
            with self.lock:
                self.errors.append((msg.level, msg.msg))

    def wait_for(self, predicate, seconds, what):
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline and not rospy.is_shutdown():
            if predicate():
                return
            time.sleep(0.02)
        self.fail(f"timed out after {seconds} s waiting for {what}; state {self.state}")

    def peak_since(self, since):
        with self.lock:
            after = [v for t, v in self.commands if t > since]
        return (max(after) if after else None), len(after)

    def stream_for(self, seconds):
        """The peak |joint velocity| and the count of commands over the next `seconds`."""
        start = time.monotonic()
        time.sleep(seconds)
        return self.peak_since(start)

    def diagnostic(self, key):
        with self.lock:
            return self.diagnostics.get(key, "")

    def test_reconfigure_running_controller(self):
        self.wait_for(lambda: self.state is not None and not self.state.holding, 30.0, "running")
        self.assertEqual(self.client.get_configuration(timeout=10.0)["max_joint_velocity"], 0.5)
        free, _ = self.stream_for(1.0)
        rospy.loginfo("peak joint velocity at %.2f m/s: %.4f rad/s", SPEED, free)
        self.assertGreater(free, 0.02)
        self.assertLess(free, self.start_cap)  # the start-up cap does not bind yet

        # (a) A lower joint cap bounds the stream from the next tick on (after the reply, give
        # the commands already on their way 0.1 s), and the IMPEDANCE keeps running.
        cap = round(free / 2.0, 4)
        reply = self.client.update_configuration({"max_joint_velocity": cap})
        self.assertAlmostEqual(reply["max_joint_velocity"], cap)
        time.sleep(0.1)
        capped, count = self.stream_for(1.0)
        rospy.loginfo(
            "peak with max_joint_velocity %.4f: %.4f rad/s (%d commands)", cap, capped, count
        )
        self.assertGreater(count, 100)
        self.assertLessEqual(capped, cap + 1e-6)
        self.assertGreater(capped, 0.9 * cap, "capped, not stopped")
        self.wait_for(
            lambda: self.diagnostic("last reconfigure").startswith(
                f"accepted: max_joint_velocity {self.start_cap:g} -> {cap:g}"
            ),
            5.0,
            "the accepted change on /diagnostics",
        )

        # (b) Above the start-up value (the hard limit): refused, the lowered cap stays.
        reply = self.client.update_configuration({"max_joint_velocity": self.start_cap + 0.1})
        self.assertAlmostEqual(reply["max_joint_velocity"], cap)
        self.assertAlmostEqual(
            self.client.get_configuration(timeout=5.0)["max_joint_velocity"], cap
        )
        after, _ = self.stream_for(0.5)
        self.assertLessEqual(after, cap + 1e-6)
        refused = (
            f"refused: max_joint_velocity = {self.start_cap + 0.1:g}: above its start-up value"
        )
        self.wait_for(
            lambda: self.diagnostic("last reconfigure").startswith(refused),
            5.0,
            "the refusal on /diagnostics",
        )
        self.assertEqual(self.diagnostic("reconfigures refused (total)"), "1")
        self.wait_for(lambda: self.errors, 5.0, "the refusal in the log")
        level, text = self.errors[-1]
        self.assertEqual(level, Log.ERROR)
        self.assertIn(f"parameter /controller/max_joint_velocity = {self.start_cap + 0.1:g}", text)

        # The start-up validation: a damping of 0 is refused, the damping and the cap are kept.
        reply = self.client.update_configuration({"impedance_linear_damping": 0.0})
        self.assertEqual(reply["impedance_linear_damping"], 100.0)
        self.assertAlmostEqual(reply["max_joint_velocity"], cap)
        self.wait_for(
            lambda: (
                self.diagnostic("last reconfigure")
                == "refused: impedance_linear_damping = 0: must be > 0"
            ),
            5.0,
            "the validation refusal on /diagnostics",
        )
        # still running at the lowered cap (with a zero damping the command is not finite: zeros)
        kept, _ = self.stream_for(0.5)
        self.assertLessEqual(kept, cap + 1e-6)
        self.assertGreater(kept, 0.9 * cap)

        # Raised back to (not above) its start-up value: accepted, the speed returns.
        reply = self.client.update_configuration({"max_joint_velocity": self.start_cap})
        self.assertAlmostEqual(reply["max_joint_velocity"], self.start_cap)
        time.sleep(0.1)
        restored, _ = self.stream_for(1.0)
        self.assertGreater(restored, 0.9 * free)
        self.assertEqual(self.diagnostic("reconfigures refused (total)"), "2")


if __name__ == "__main__":
    rospy.init_node("controller_reconfigure_test")
    rostest.rosrun("online_behavior_selection", "controller_reconfigure", ReconfigureTest)
