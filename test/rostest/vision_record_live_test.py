#!/usr/bin/env python3
"""`record_views live`: labels from a topic (with a pause), rate limiting, camera poses from tf,
and a complete bag after Ctrl-C that train_vision's reader accepts; `record_views goal-view`:
colour, aligned depth, intrinsics and the tf pose written in the goal-view format."""

import os
import pathlib
import signal
import subprocess
import tempfile
import unittest

import numpy as np
import rospy
import rostest
import tf2_ros
from geometry_msgs.msg import TransformStamped
from rosbags.highlevel import AnyReader
from sensor_msgs.msg import CameraInfo, Image
from std_msgs.msg import String

from online_behavior_selection.vision.bag_io import ReadReport, read_labelled_images
from online_behavior_selection.vision.views import read_goal_view

CAMERA_XYZ = (0.5, -0.1, 0.7)


class RecordLiveTest(unittest.TestCase):
    def test_records_labelled_views_with_poses(self):
        static = tf2_ros.StaticTransformBroadcaster()
        tf = TransformStamped()
        tf.header.stamp, tf.header.frame_id = rospy.Time.now(), "wam/base_link"
        tf.child_frame_id = "camera_color_optical_frame"
        tf.transform.translation.x, tf.transform.translation.y, tf.transform.translation.z = (
            CAMERA_XYZ
        )
        tf.transform.rotation.w = 1.0
        static.sendTransform(tf)
        images = rospy.Publisher("/camera/color/image_raw", Image, queue_size=5)
        labels = rospy.Publisher("/test_label", String, queue_size=5, latch=True)
        bag = os.path.join(tempfile.mkdtemp(), "live.bag")
        recorder = subprocess.Popen(
            ["rosrun", "online_behavior_selection", "record_views", "live", "--bag", bag]
            + ["--label-topic", "/test_label", "--rate", "10"]
        )
        rng = np.random.default_rng(0)
        frame = rng.integers(0, 256, (48, 64, 3), dtype=np.uint8)
        deadline = rospy.Time.now() + rospy.Duration(30)
        while images.get_num_connections() == 0:
            self.assertLess(rospy.Time.now(), deadline, "record_views did not subscribe")
            rospy.sleep(0.05)
        rospy.sleep(0.5)  # its label subscriber and tf listener connect too
        schedule = [("drawer_far", 1.5), ("", 0.6), ("pregrasp_view", 1.5)]
        rate = rospy.Rate(30)
        for label, seconds in schedule:
            labels.publish(String(label))
            end = rospy.Time.now() + rospy.Duration(seconds)
            while rospy.Time.now() < end:
                msg = Image(height=48, width=64, encoding="bgr8", step=192, data=frame.tobytes())
                msg.header.stamp, msg.header.frame_id = rospy.Time.now(), tf.child_frame_id
                images.publish(msg)
                rate.sleep()
        recorder.send_signal(signal.SIGINT)
        self.assertEqual(recorder.wait(timeout=20), 0)
        self.assertTrue(os.path.exists(bag) and not os.path.exists(bag + ".partial"))

        report = ReadReport()
        samples = list(read_labelled_images([bag], report=report))
        counts = {
            label: sum(s.label == label for s in samples)
            for label in ("drawer_far", "pregrasp_view")
        }
        self.assertEqual({s.label for s in samples}, {"drawer_far", "pregrasp_view"})
        for label, n in counts.items():  # 10/s for 1.5 s, not 30/s
            self.assertTrue(8 <= n <= 17, f"{label}: {n} images")
        np.testing.assert_array_equal(samples[0].image, frame)
        with AnyReader([pathlib.Path(bag)]) as reader:
            conns = [c for c in reader.connections if c.topic == "/vision/camera_pose"]
            poses = [reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages(conns)]
        self.assertEqual(len(poses), len(samples))
        p = poses[0].pose.position
        np.testing.assert_allclose([p.x, p.y, p.z], CAMERA_XYZ, atol=1e-9)
        self.assertEqual(poses[0].header.frame_id, "wam/base_link")

    def test_goal_view_from_colour_depth_info_and_tf(self):
        static = tf2_ros.StaticTransformBroadcaster()
        tf = TransformStamped()
        tf.header.stamp, tf.header.frame_id = rospy.Time.now(), "wam/base_link"
        tf.child_frame_id = "camera_color_optical_frame"
        tf.transform.translation.x, tf.transform.translation.y, tf.transform.translation.z = (
            CAMERA_XYZ
        )
        tf.transform.rotation.z, tf.transform.rotation.w = np.sin(0.25), np.cos(0.25)  # 0.5 rad
        static.sendTransform(tf)
        colour_pub = rospy.Publisher("/camera/color/image_raw", Image, queue_size=5)
        depth_pub = rospy.Publisher("/camera/aligned_depth_to_color/image_raw", Image, queue_size=5)
        info_pub = rospy.Publisher(
            "/camera/color/camera_info", CameraInfo, queue_size=1, latch=True
        )
        K = [600.0, 0.0, 32.0, 0.0, 600.0, 24.0, 0.0, 0.0, 1.0]
        info_pub.publish(CameraInfo(width=64, height=48, K=K))
        views_dir = tempfile.mkdtemp()
        recorder = subprocess.Popen(
            ["rosrun", "online_behavior_selection", "record_views", "goal-view"]
            + ["--views-dir", views_dir, "--task", "drawer_opening", "--view-id", "pregrasp"]
        )
        rng = np.random.default_rng(1)
        colour = rng.integers(0, 256, (48, 64, 3), dtype=np.uint8)
        depth = rng.integers(300, 2000, (48, 64), dtype=np.uint16)
        rate = rospy.Rate(30)
        deadline = rospy.Time.now() + rospy.Duration(30)
        while recorder.poll() is None:
            self.assertLess(rospy.Time.now(), deadline, "record_views goal-view did not finish")
            stamp = rospy.Time.now()
            for pub, array, encoding in ((colour_pub, colour, "bgr8"), (depth_pub, depth, "16UC1")):
                msg = Image(height=48, width=64, encoding=encoding, step=array.strides[0])
                msg.data = array.tobytes()
                msg.header.stamp, msg.header.frame_id = stamp, tf.child_frame_id
                pub.publish(msg)
            rate.sleep()
        self.assertEqual(recorder.returncode, 0)
        view = read_goal_view(views_dir, "pregrasp")
        np.testing.assert_array_equal(view.color, colour)
        np.testing.assert_array_equal(view.depth_mm, depth)
        np.testing.assert_allclose(view.K.ravel(), K)
        np.testing.assert_allclose(view.T_base_camera[:3, 3], CAMERA_XYZ, atol=1e-9)
        np.testing.assert_allclose(view.T_base_camera[0, :2], [np.cos(0.5), -np.sin(0.5)])
        self.assertEqual((view.task, view.view_id), ("drawer_opening", "pregrasp"))


if __name__ == "__main__":
    rospy.init_node("vision_record_live_test")
    rostest.rosrun("online_behavior_selection", "vision_record_live", RecordLiveTest)
