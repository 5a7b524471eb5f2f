#!/usr/bin/env python3
"""rostest node: the smoke scenario's disturbances happen at their scheduled sim times."""

import threading
import time
import unittest

import numpy as np
import rospy
import rostest
from geometry_msgs.msg import PoseStamped, WrenchStamped
from sensor_msgs.msg import Image
from std_msgs.msg import Header

END = 3.4


class SimScenarioTest(unittest.TestCase):
    def setUp(self):
        self.lock = threading.Lock()
        self.poses, self.wrenches, self.images = [], [], []
        self.done = threading.Event()
        self.ack = rospy.Publisher("/lockstep/ack", Header, queue_size=10, tcp_nodelay=True)
        # The stamped copy of the FT stream, published with /fts/fts_states or not at all: its
        # stamps time the samples exactly, where rospy.get_time() on receipt of the unstamped
        # topic ran late on a loaded machine (samples of < 2.0 s seen at 2.01-2.19 s).
        rospy.Subscriber(
            "/fts/wrench_stamped", WrenchStamped, self._on_wrench, queue_size=1000, tcp_nodelay=True
        )
        rospy.Subscriber("/camera/color/image_raw", Image, self._on_image, queue_size=10)
        while self.ack.get_num_connections() == 0:
            time.sleep(0.05)  # wall clock: sim time waits for the first ack
        rospy.Subscriber("/wam/pose", PoseStamped, self._on_pose, queue_size=1000, tcp_nodelay=True)

    def _on_wrench(self, msg):
        with self.lock:
            self.wrenches.append((msg.header.stamp.to_sec(), msg.wrench.force.x))

    def _on_image(self, msg):
        rgb = np.frombuffer(msg.data, np.uint8)
        with self.lock:
            self.images.append((msg.header.stamp.to_sec(), float(rgb.mean()), float(rgb.std())))

    def _on_pose(self, msg):
        t = msg.header.stamp.to_sec()
        p = msg.pose.position
        with self.lock:
            self.poses.append((t, p.x, p.y, p.z))
        self.ack.publish(Header(stamp=msg.header.stamp, frame_id="sim_scenario_test"))
        if t >= END:
            self.done.set()

    def test_disturbances_on_schedule(self):
        self.assertTrue(self.done.wait(100.0), "sim time did not reach the end")
        with self.lock:
            poses = np.array(self.poses)
            wrenches = np.array(self.wrenches)
            images = np.array(self.images)

        def at(arr, t0, t1):
            return arr[(arr[:, 0] >= t0) & (arr[:, 0] < t1)]

        # push along world +y (= base +y) from 0.5 s to 1.0 s: the tool gives way, then returns
        y_before = at(poses, 0.3, 0.5)[:, 2].mean()
        y_push = at(poses, 0.9, 1.0)[:, 2].mean()
        y_after = at(poses, 1.8, 2.0)[:, 2].mean()
        rospy.loginfo(f"tool y: before {y_before:.4f}, pushed {y_push:.4f}, after {y_after:.4f}")
        self.assertGreater(y_push - y_before, 0.005)
        self.assertLess(abs(y_after - y_before), 0.003)
        # FT bias step of +3 N on Fx at 1.5 s
        fx_before = at(wrenches, 1.2, 1.5)[:, 1].mean()
        fx_after = at(wrenches, 1.6, 1.95)[:, 1].mean()
        self.assertAlmostEqual(fx_after - fx_before, 3.0, delta=0.3)
        # the FT topic is silent from 2.0 s to 2.2 s, and only then
        self.assertEqual(len(at(wrenches, 2.01, 2.19)), 0)
        self.assertGreater(len(at(wrenches, 2.25, 2.45)), 90)
        # frames captured while occluded (2.5 .. 3.0 s) are dark and flat
        occluded = at(images, 2.5, 3.0)
        clear = at(images, 1.0, 2.4)
        self.assertGreater(len(occluded), 5)
        self.assertTrue(np.all(occluded[:, 2] < 1.0) and np.all(clear[:, 2] > 20.0))


if __name__ == "__main__":
    rospy.init_node("sim_scenario_test")
    rostest.rosrun("online_behavior_selection", "sim_scenario", SimScenarioTest)
