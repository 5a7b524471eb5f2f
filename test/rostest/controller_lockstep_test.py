#!/usr/bin/env python3
"""rostest: the controller in lockstep mode acts as the simulator expects (doc/interfaces.md).

The test plays the simulator: publishes /clock, then a joint state and a wrench stamped with that
sim time, and waits for the controller's /lockstep/ack before advancing 2 ms. It checks one
velocity command per joint state, acks naming the node and carrying the processed stamp, an ack
also for a rejected (NaN) joint state, holding once bad samples outlast the timeout, and resuming.
"""

import threading
import time
import unittest

import rospy
import rostest
from geometry_msgs.msg import WrenchStamped
from online_behavior_selection.msg import ControllerCommand, ControllerState
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Header

JOINTS = [f"wam_j{i}" for i in range(1, 8)]
Q_WORKING = [0.0, 0.6, 0.0, 1.9, 0.0, -0.9, 0.0]
DT = 0.002


class LockstepTest(unittest.TestCase):
    def setUp(self):
        self.cond = threading.Condition()
        self.acks = []
        self.commands = 0
        self.state = None
        rospy.Subscriber("/lockstep/ack", Header, self.on_ack, queue_size=100)
        rospy.Subscriber("/wam/jnt_vel_cmd", rospy.AnyMsg, self.on_command, queue_size=100)
        rospy.Subscriber("/controller/state", ControllerState, self.on_state, queue_size=10)
        self.clock_pub = rospy.Publisher("/clock", Clock, queue_size=1)
        self.joint_pub = rospy.Publisher("/wam/joint_states", JointState, queue_size=10)
        self.wrench_pub = rospy.Publisher("/supervisor/wrench", WrenchStamped, queue_size=10)
        self.command_pub = rospy.Publisher(
            "/supervisor/command", ControllerCommand, queue_size=1, latch=True
        )
        self.sim_time = 1.0

    def on_ack(self, msg):
        with self.cond:
            self.acks.append(msg)
            self.cond.notify_all()

    def on_command(self, _msg):
        with self.cond:
            self.commands += 1

    def on_state(self, msg):
        self.state = msg

    def step(self, position):
        """One simulator step: publish the samples of sim time t, wait for the ack of t."""
        t = rospy.Time.from_sec(self.sim_time)
        self.clock_pub.publish(Clock(clock=t))
        wrench = WrenchStamped()
        wrench.header.stamp = t
        wrench.header.frame_id = "wam/tool"
        self.wrench_pub.publish(wrench)
        js = JointState(name=JOINTS, position=position)
        js.header.stamp = t
        with self.cond:
            n_acks = len(self.acks)
        self.joint_pub.publish(js)
        deadline = time.monotonic() + 2.0
        with self.cond:
            while not any(a.stamp == t for a in self.acks[n_acks:]):
                remaining = deadline - time.monotonic()
                self.assertGreater(remaining, 0.0, f"no ack for sim time {self.sim_time:.3f}")
                self.cond.wait(remaining)
            ack = next(a for a in self.acks[n_acks:] if a.stamp == t)
        self.sim_time += DT
        return ack

    def wait_connected(self):
        deadline = time.monotonic() + 30.0
        while (
            self.joint_pub.get_num_connections() == 0 or self.clock_pub.get_num_connections() == 0
        ):
            self.assertLess(time.monotonic(), deadline, "controller did not subscribe")
            time.sleep(0.05)
        self.clock_pub.publish(Clock(clock=rospy.Time.from_sec(self.sim_time)))
        time.sleep(0.5)  # let the other subscriptions connect as well

    def test_one_command_and_ack_per_joint_state(self):
        self.wait_connected()
        cmd = ControllerCommand(sequence=1, state="approach", controller="forward")
        cmd.type = ControllerCommand.IMPEDANCE
        cmd.motion_direction.z = 1.0
        cmd.speed = 0.02
        cmd.header.stamp = rospy.Time.from_sec(self.sim_time)
        self.command_pub.publish(cmd)
        time.sleep(0.3)

        ack = self.step(Q_WORKING)
        self.assertEqual(ack.frame_id, "/controller")
        # The command of that step travels on another connection than its ack and may land
        # after it: let it arrive before counting, or it is counted among the next 200.
        time.sleep(0.2)
        with self.cond:
            start_commands = self.commands
        steps = 200
        for _ in range(steps):
            self.step(Q_WORKING)
        time.sleep(0.3)
        with self.cond:
            self.assertEqual(self.commands - start_commands, steps)
        self.assertIsNotNone(self.state)
        self.assertFalse(self.state.holding, self.state.hold_reason)

        # Bad samples are acked, and past the 0.05 s timeout the controller holds.
        bad = list(Q_WORKING)
        bad[2] = float("nan")
        for _ in range(40):
            self.step(bad)
        time.sleep(0.2)
        self.step(bad)
        time.sleep(0.2)
        self.assertTrue(self.state.holding)
        self.assertIn("joint_states stale", self.state.hold_reason)

        for _ in range(30):
            self.step(Q_WORKING)
        time.sleep(0.2)
        self.step(Q_WORKING)
        time.sleep(0.2)
        self.assertFalse(self.state.holding, self.state.hold_reason)


if __name__ == "__main__":
    rospy.init_node("controller_lockstep_test")
    rostest.rosrun("online_behavior_selection", "controller_lockstep", LockstepTest)
