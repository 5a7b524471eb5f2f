#!/usr/bin/env python3
"""Publishes rendered top-down drawer scenes to the ball_detector node and checks detections
(pixel centre, radius, 3-D centre in the optical frame) against ground truth; a malformed frame
must give no detections but an ack, and the node must keep working afterwards."""

import threading
import unittest

import numpy as np
import rospy
import rostest
from online_behavior_selection.msg import BallDetections
from sensor_msgs.msg import CameraInfo, Image
from std_msgs.msg import Header

from online_behavior_selection.vision.synthetic import render_ball_scene

FRAME = "camera_color_optical_frame"


def image_msg(array, encoding, stamp):
    msg = Image(height=array.shape[0], width=array.shape[1], encoding=encoding)
    msg.header.stamp, msg.header.frame_id = stamp, FRAME
    msg.step = array.strides[0]
    msg.data = array.tobytes()
    return msg


class BallDetectorNodeTest(unittest.TestCase):
    def setUp(self):
        self.detections, self.acks = {}, set()
        self.lock = threading.Lock()
        rospy.Subscriber("/ball_detector/balls", BallDetections, self.on_balls)
        rospy.Subscriber("/lockstep/frame_ack", Header, self.on_ack)
        self.colour = rospy.Publisher("/camera/color/image_raw", Image, queue_size=5)
        self.depth = rospy.Publisher(
            "/camera/aligned_depth_to_color/image_raw", Image, queue_size=5
        )
        self.info = rospy.Publisher(
            "/camera/color/camera_info", CameraInfo, queue_size=1, latch=True
        )
        deadline = rospy.Time.now() + rospy.Duration(20)
        while self.colour.get_num_connections() == 0 or self.depth.get_num_connections() == 0:
            self.assertLess(rospy.Time.now(), deadline, "ball_detector did not subscribe")
            rospy.sleep(0.05)
        self.stamp = rospy.Time(1000)

    def on_balls(self, msg):
        with self.lock:
            self.detections[msg.header.stamp] = msg

    def on_ack(self, msg):
        with self.lock:
            self.acks.add(msg.stamp)

    def send(self, scene, colour_encoding="bgr8"):
        self.stamp += rospy.Duration(1.0 / 30.0)
        info = CameraInfo(width=640, height=480)
        info.header.frame_id = FRAME
        info.K = scene.K.ravel().tolist()
        self.info.publish(info)
        rospy.sleep(0.05)
        colour = scene.image if colour_encoding == "bgr8" else scene.depth_mm
        self.colour.publish(image_msg(colour, colour_encoding, self.stamp))
        self.depth.publish(image_msg(scene.depth_mm, "16UC1", self.stamp))
        return self.stamp

    def wait_ack(self, stamp, expect_detections=True):
        """The frame's detections once its ack came (None if there were none)."""
        deadline = rospy.Time.now() + rospy.Duration(10)
        while rospy.Time.now() < deadline:
            with self.lock:
                acked = stamp in self.acks
            if acked:
                break
            rospy.sleep(0.01)
        else:
            self.fail(f"no lockstep ack for the frame stamped {stamp.to_sec()}")
        # The node publishes the detections before the ack, but the two topics reach this test
        # on separate connections, so under load the detections can come later (a CI run beside
        # a full evaluation): wait for them, or a while for none to come.
        deadline = rospy.Time.now() + rospy.Duration(5.0 if expect_detections else 0.5)
        while rospy.Time.now() < deadline:
            with self.lock:
                if stamp in self.detections:
                    return self.detections[stamp]
            rospy.sleep(0.01)
        return None

    def check_scene(self, seed, n_balls):
        scene = render_ball_scene(np.random.default_rng(seed), n_balls=n_balls, occluders=0)
        msg = self.wait_ack(self.send(scene))
        self.assertIsNotNone(msg, "no BallDetections for a good frame")
        self.assertEqual(msg.header.frame_id, FRAME)
        self.assertEqual(len(msg.balls), len(scene.balls))
        for truth in scene.balls:
            best = min(msg.balls, key=lambda b: np.hypot(b.u - truth.u, b.v - truth.v))
            self.assertLess(np.hypot(best.u - truth.u, best.v - truth.v), 0.3 * truth.radius_px)
            position = [best.position.x, best.position.y, best.position.z]
            np.testing.assert_allclose(position, truth.position, atol=0.01)
            self.assertGreater(best.score, 0.0)

    def test_detections_bad_frames_and_recovery(self):
        self.check_scene(seed=11, n_balls=3)
        bad = render_ball_scene(np.random.default_rng(12), n_balls=2, occluders=0)
        stamp = self.send(bad, colour_encoding="16UC1")  # a depth image on the colour topic
        self.assertIsNone(
            self.wait_ack(stamp, expect_detections=False),
            "a malformed frame must give no detections",
        )
        self.check_scene(seed=13, n_balls=2)
        empty = render_ball_scene(np.random.default_rng(14), n_balls=0)
        msg = self.wait_ack(self.send(empty))
        self.assertIsNotNone(msg)
        self.assertEqual(len(msg.balls), 0)


if __name__ == "__main__":
    rospy.init_node("vision_ball_detector_test")
    rostest.rosrun("online_behavior_selection", "vision_ball_detector", BallDetectorNodeTest)
