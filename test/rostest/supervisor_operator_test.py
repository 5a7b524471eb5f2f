#!/usr/bin/env python3
"""The operator's services, confirm mode and live reconfiguration on a running supervisor."""

import threading
import time
import unittest

import numpy as np
import rospy
import rostest
from diagnostic_msgs.msg import DiagnosticArray
from dynamic_reconfigure.client import Client as ReconfigureClient
from geometry_msgs.msg import PoseStamped, Wrench
from online_behavior_selection.msg import Belief, ControllerCommand
from online_behavior_selection.srv import OperatorRequest, StateRequest
from supervisor_ft_sequence import raw_reading, task_signatures, tool_load

# tool along base x, x down (the quaternion published below)
R_TOOL = np.array([[0, 0, -1], [0, 1, 0], [1, 0, 0]], float)
CONTROLLERS = {"free_space": "ibvs_to_pregrasp", "front_plate_contact": "slide_down_to_handle"}


class SupervisorOperator(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.lock = threading.Lock()
        cls.beliefs, cls.commands, cls.diagnostics = [], [], []
        rospy.Subscriber("/supervisor/belief", Belief, cls._keep(cls.beliefs), queue_size=1000)
        rospy.Subscriber(
            "/supervisor/command", ControllerCommand, cls._keep(cls.commands), queue_size=100
        )
        rospy.Subscriber("/diagnostics", DiagnosticArray, cls._keep(cls.diagnostics), queue_size=50)
        cls.pub_w = rospy.Publisher("/fts/fts_states", Wrench, queue_size=100)
        cls.pub_p = rospy.Publisher("/wam/pose", PoseStamped, queue_size=10)
        cls.signature = "free_space"
        # each state's FT model mean from the task file, with the supervisor's tool load
        cls.signatures = dict(task_signatures(["free_space", "front_plate_contact"]))
        cls.tool = tool_load()
        cls.streaming = True
        for name in ("pin_state", "release", "pause", "resume", "confirm"):
            rospy.wait_for_service(f"/supervisor/{name}", timeout=30)
        cls.pin = rospy.ServiceProxy("/supervisor/pin_state", StateRequest)
        cls.confirm = rospy.ServiceProxy("/supervisor/confirm", StateRequest)
        cls.release = rospy.ServiceProxy("/supervisor/release", OperatorRequest)
        cls.pause = rospy.ServiceProxy("/supervisor/pause", OperatorRequest)
        cls.resume = rospy.ServiceProxy("/supervisor/resume", OperatorRequest)
        cls.reconfigure = ReconfigureClient("/supervisor", timeout=30)
        cls.stream = threading.Thread(target=cls._stream, daemon=True)
        cls.stream.start()

    @classmethod
    def _keep(cls, into):
        def keep(msg):
            with cls.lock:
                into.append(msg)

        return keep

    @classmethod
    def _stream(cls):
        """Pose and raw FT at 500 Hz, with the weight of the tool as wam_node reports it."""
        rng = np.random.default_rng(7)
        pose = PoseStamped()
        pose.pose.orientation.y, pose.pose.orientation.w = -np.sqrt(0.5), np.sqrt(0.5)
        rate = rospy.Rate(500)
        while cls.streaming and not rospy.is_shutdown():
            pose.header.stamp = rospy.Time.now()
            cls.pub_p.publish(pose)
            env = cls.signatures[cls.signature]
            noise = rng.normal(0, 0.2, 6) * [1, 1, 1, 0.1, 0.1, 0.1]
            v = raw_reading(env, R_TOOL, cls.tool) + noise
            w = Wrench()
            w.force.x, w.force.y, w.force.z, w.torque.x, w.torque.y, w.torque.z = v
            try:
                cls.pub_w.publish(w)
                rate.sleep()
            except rospy.ROSException:  # shutting down
                return

    @classmethod
    def tearDownClass(cls):
        cls.streaming = False
        cls.stream.join(timeout=2.0)

    def setUp(self):
        # every test starts autonomous, released, running, on free space
        self.reconfigure.update_configuration({"autonomy": "full", "command_rate": 10.0})
        self.release(requested_by="")
        self.resume(requested_by="")
        self.__class__.signature = "free_space"
        self.wait_for(lambda b, c: c.controller == CONTROLLERS["free_space"], "free space runs")

    def latest(self):
        with self.lock:
            return (self.beliefs[-1] if self.beliefs else None), (
                self.commands[-1] if self.commands else None
            )

    def wait_for(self, condition, what, timeout=15.0):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            b, c = self.latest()
            if b is not None and c is not None and condition(b, c):
                return b, c
            time.sleep(0.02)
        b, c = self.latest()
        self.fail(f"timed out waiting for: {what}; last belief {b}, last command {c}")

    def test_pin_runs_the_pinned_state_and_release_returns_to_the_belief(self):
        reply = self.pin(state="front_plate_contact", requested_by="operator_alice")
        self.assertTrue(reply.success, reply.message)
        b, c = self.wait_for(
            lambda b, c: c.controller == CONTROLLERS["front_plate_contact"], "the pin runs"
        )
        b, _ = self.wait_for(lambda b, c: b.operator_mode == "pinned", "belief shows the pin")
        self.assertEqual(
            (b.operator_state, b.operator_source), ("front_plate_contact", "operator_alice")
        )
        self.assertEqual(b.map_state, "free_space")  # the belief keeps filtering
        self.assertEqual(b.active_controller, CONTROLLERS["front_plate_contact"])
        self.assertTrue(self.release(requested_by="operator_alice").success)
        self.wait_for(
            lambda b, c: c.controller == CONTROLLERS["free_space"] and b.operator_mode == "",
            "released to the belief",
        )

    def test_pin_of_an_unknown_state_is_refused(self):
        reply = self.pin(state="lid_open", requested_by="")
        self.assertFalse(reply.success)
        self.assertIn("lid_open", reply.message)
        self.assertFalse(self.release(requested_by="").success)  # nothing pinned

    def test_pause_holds_keeping_the_hand_and_resume_goes_on(self):
        self.assertTrue(self.pause(requested_by="").success)
        _, c = self.wait_for(lambda b, c: c.type == ControllerCommand.HOLD, "the arm holds")
        self.assertEqual(c.hand_inflation, -1.0)  # the hand kept as it is
        self.assertIn("supervisor_operator", c.reason)  # the caller's name when none is given
        b, _ = self.wait_for(lambda b, c: b.operator_mode == "paused", "belief shows the pause")
        self.assertEqual(b.active_controller, "hold")
        self.assertTrue(self.resume(requested_by="").success)
        self.wait_for(
            lambda b, c: c.controller == CONTROLLERS["free_space"] and b.operator_mode == "",
            "running again",
        )

    def test_confirm_mode_waits_holding_then_runs_and_times_out_into_a_pause(self):
        self.reconfigure.update_configuration({"autonomy": "confirm", "confirm_timeout": 1.5})
        self.__class__.signature = "front_plate_contact"
        b, c = self.wait_for(lambda b, c: b.operator_mode == "waiting", "a change waits")
        self.assertEqual(b.operator_state, "front_plate_contact")
        self.assertEqual(c.type, ControllerCommand.HOLD)
        self.assertIn("confirm", c.reason)
        wrong = self.confirm(state="drawer_open", requested_by="")
        self.assertFalse(wrong.success)
        self.assertTrue(self.confirm(state="front_plate_contact", requested_by="bob").success)
        self.wait_for(
            lambda b, c: c.controller == CONTROLLERS["front_plate_contact"], "the confirmed runs"
        )
        # unconfirmed for 1.5 s: paused, and it stays held
        self.__class__.signature = "free_space"
        self.wait_for(lambda b, c: b.operator_mode == "waiting", "the next change waits")
        b, c = self.wait_for(lambda b, c: b.operator_mode == "paused", "the timeout pauses")
        self.assertIn("confirm timeout", b.operator_source)
        time.sleep(0.5)
        _, c = self.latest()
        self.assertEqual(c.type, ControllerCommand.HOLD)
        self.assertTrue(self.resume(requested_by="").success)
        self.wait_for(lambda b, c: b.operator_mode == "waiting", "asks again after resume")
        self.assertTrue(self.confirm(state="", requested_by="").success)
        self.wait_for(lambda b, c: c.controller == CONTROLLERS["free_space"], "runs after confirm")

    def test_reconfigured_command_rate_changes_the_repeat_rate(self):
        def rate_over(seconds):
            with self.lock:
                n0 = len(self.commands)
            time.sleep(seconds)
            with self.lock:
                return (len(self.commands) - n0) / seconds

        slow = rate_over(2.0)
        result = self.reconfigure.update_configuration({"command_rate": 40.0})
        self.assertEqual(result["command_rate"], 40.0)
        fast = rate_over(2.0)
        self.assertLess(slow, 15.0)
        self.assertGreater(fast, 30.0)
        self.assertIn("accepted: command_rate", self.diagnostic("last reconfigure"))

    def test_a_refused_reconfigure_leaves_every_value_as_it_was(self):
        before = self.reconfigure.get_configuration(timeout=10)
        # A_ii = 0.1 is below 1/K for the drawer's five states: refused, whole
        result = self.reconfigure.update_configuration(
            {"self_probability": 0.1, "reactive_margin": 0.3}
        )
        self.assertEqual(result["self_probability"], before["self_probability"])
        self.assertEqual(result["reactive_margin"], before["reactive_margin"])
        self.assertIn("refused", self.diagnostic("last reconfigure"))
        self.assertIn("self_probability", self.diagnostic("last reconfigure"))

    def diagnostic(self, key, timeout=5.0):
        """The newest value of the supervisor's diagnostic `key` published after now."""
        with self.lock:
            start = len(self.diagnostics)
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            with self.lock:
                fresh = self.diagnostics[start:]
            for arr in reversed(fresh):
                for st in arr.status:
                    if "supervisor" in st.name:
                        values = {kv.key: kv.value for kv in st.values}
                        if key in values:
                            return values[key]
            time.sleep(0.1)
        self.fail(f"no diagnostic {key!r} within {timeout} s")


if __name__ == "__main__":
    rospy.init_node("supervisor_operator_tester")
    rostest.rosrun("online_behavior_selection", "supervisor_operator", SupervisorOperator)
