#!/usr/bin/env python3
"""rostest node for wam_sim: streams joint velocities in lockstep and measures topic rates."""

import threading
import time
import unittest

import numpy as np
import rosgraph
import rospy
import rostest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped, Wrench
from sensor_msgs.msg import CameraInfo, Image, JointState
from std_msgs.msg import Header

from online_behavior_selection.simulation.node import WamRTJointVel

VELOCITY = np.array([0.10, -0.10, 0.08, 0.12, 0.15, -0.15, 0.20])
COMMAND_PERIOD = 0.01  # 100 Hz, like a controller
STREAM_UNTIL = 2.0  # s sim time
BAD_FROM, BAD_UNTIL = 1.3, 1.4  # wrong length / NaN commands in the middle of the stream
END = 3.0


class SimInterfaceTest(unittest.TestCase):
    def setUp(self):
        self.lock = threading.Lock()
        self.joint_log = []  # (t, q)
        self.stamps = {
            "joint_states": [],
            "pose": [],
            "fts": [],
            "color": [],
            "depth": [],
            "info": [],
        }
        self.info = None
        self.color = None
        self.next_command = 0.5
        self.done = threading.Event()
        self.cmd = rospy.Publisher(
            "/wam/jnt_vel_cmd", WamRTJointVel, queue_size=10, tcp_nodelay=True
        )
        self.ack = rospy.Publisher("/lockstep/ack", Header, queue_size=10, tcp_nodelay=True)
        rospy.Subscriber("/wam/pose", PoseStamped, self._stamp("pose"), tcp_nodelay=True)
        rospy.Subscriber("/fts/fts_states", Wrench, self._now("fts"), tcp_nodelay=True)
        rospy.Subscriber("/camera/color/image_raw", Image, self._on_color)
        rospy.Subscriber("/camera/aligned_depth_to_color/image_raw", Image, self._stamp("depth"))
        rospy.Subscriber("/camera/color/camera_info", CameraInfo, self._on_info)
        self.diagnostics = None
        rospy.Subscriber("/diagnostics", DiagnosticArray, self._on_diag)
        # wait until the publishers are connected before the first ack releases the sim
        while self.cmd.get_num_connections() == 0 or self.ack.get_num_connections() == 0:
            time.sleep(0.05)  # wall clock: sim time does not advance before the first ack
        rospy.Subscriber(
            "/wam/joint_states", JointState, self._on_joints, queue_size=1000, tcp_nodelay=True
        )

    def _stamp(self, key):
        def cb(msg):
            with self.lock:
                self.stamps[key].append(msg.header.stamp.to_sec())

        return cb

    def _now(self, key):
        def cb(_msg):
            with self.lock:
                self.stamps[key].append(rospy.get_time())

        return cb

    def _on_color(self, msg):
        with self.lock:
            self.stamps["color"].append(msg.header.stamp.to_sec())
            self.color = msg

    def _on_diag(self, msg):
        for status in msg.status:
            if status.name == "wam_sim: driver":
                self.diagnostics = {kv.key: kv.value for kv in status.values}

    def _on_info(self, msg):
        with self.lock:
            self.stamps["info"].append(msg.header.stamp.to_sec())
            self.info = msg

    def _on_joints(self, msg):
        if self.done.is_set():
            return  # measurement over; the node may be shutting down
        t = msg.header.stamp.to_sec()
        with self.lock:
            self.joint_log.append((t, np.array(msg.position)))
            self.stamps["joint_states"].append(t)
        if t <= STREAM_UNTIL and t >= self.next_command - 1e-9:
            velocities = VELOCITY.tolist()
            if BAD_FROM <= t < BAD_UNTIL:  # a careful driver ignores these, keeps streaming
                k = round(t / COMMAND_PERIOD)
                velocities = [5.0] * 6 if k % 2 else [5.0] * 6 + [float("nan")]
            self.cmd.publish(WamRTJointVel(velocities=velocities))
            self.next_command += COMMAND_PERIOD
        self.ack.publish(Header(stamp=msg.header.stamp, frame_id="sim_interface_test"))
        if t >= END:
            self.done.set()

    def test_velocity_and_rates(self):
        self.assertTrue(self.done.wait(100.0), "sim time did not reach the end")
        master = rosgraph.Master("/sim_interface_test")
        types = dict(master.getTopicTypes())
        self.assertEqual(types.get("/wam/jnt_vel_cmd"), "wam_msgs/RTJointVel")
        with self.lock:
            log = list(self.joint_log)
            stamps = {k: np.array(v) for k, v in self.stamps.items()}
        t = np.array([x[0] for x in log])
        q = np.array([x[1] for x in log])
        # measured joint velocity over the steady part of the stream
        a, b = np.searchsorted(t, 1.0), np.searchsorted(t, 1.9)
        measured = (q[b] - q[a]) / (t[b] - t[a])
        rospy.loginfo(f"commanded {VELOCITY}, measured {measured.round(4)}")
        np.testing.assert_allclose(measured, VELOCITY, rtol=0.05, atol=0.003)
        # after the stream stops, the driver holds within 0.3 s + settling
        c = np.searchsorted(t, STREAM_UNTIL + 0.5)
        still = np.abs(q[-1] - q[c]).max()
        self.assertLess(still, 0.003, f"moved {still} rad after the hold")

        def rate(ts, lo=0.5, hi=END - 0.1):
            ts = ts[(ts >= lo) & (ts <= hi)]
            return (len(ts) - 1) / (ts[-1] - ts[0])

        rates = {k: rate(v) for k, v in stamps.items()}
        rospy.loginfo(f"rates in sim time: { {k: round(v, 1) for k, v in rates.items()} }")
        for key in ("joint_states", "pose", "fts"):
            self.assertAlmostEqual(rates[key], 500.0, delta=10.0, msg=key)
        for key in ("color", "depth", "info"):
            self.assertAlmostEqual(rates[key], 30.0, delta=1.5, msg=key)
        self.assertEqual((self.info.width, self.info.height), (self.color.width, self.color.height))
        self.assertEqual(self.color.encoding, "rgb8")
        # the bad commands were counted (5 wrong length, 5 NaN in 0.1 s at 100 Hz), none applied
        counts = self.diagnostics
        self.assertIsNotNone(counts)
        self.assertEqual((int(counts["bad_length"]), int(counts["not_finite"])), (5, 5))
        self.assertEqual(int(counts["first_ignored"]), 1)


if __name__ == "__main__":
    rospy.init_node("sim_interface_test")
    rostest.rosrun("online_behavior_selection", "sim_interface", SimInterfaceTest)
