#!/usr/bin/env python3
"""rostest: IBVS end to end through the nodelet (image thread, servo-law thread, tick).

A goal view of a textured plane is written in the documented format; the camera then sees the
same plane from a displaced pose (homography + analytic depth). With the arm held still by a fake
driver, the controller must run IBVS with a pixel error near the rendered displacement and
non-zero joint velocities; images with a wrong encoding are rejected (hold once images are
stale), and good images resume it.
"""

import os
import shutil
import tempfile
import threading
import time
import unittest

import cv2
import numpy as np
import rospy
import rostest
from controller_fakes import FakeDriver, joint_velocities
from nodelet.srv import NodeletLoad
from online_behavior_selection.msg import ControllerCommand, ControllerState
from sensor_msgs.msg import CameraInfo, Image

WIDTH, HEIGHT, F = 640, 480, 525.0
K = np.array([[F, 0, 319.5], [0, F, 239.5], [0, 0, 1.0]])
PLANE_DEPTH = 0.6  # m, fronto-parallel to the goal camera


def texture(seed=3):
    rng = np.random.default_rng(seed)
    img = rng.integers(0, 255, (HEIGHT, WIDTH, 3), dtype=np.uint8)
    img = cv2.GaussianBlur(img, (0, 0), 3.0)
    for _ in range(250):
        colour = [int(c) for c in rng.integers(0, 255, 3)]
        p = (int(rng.integers(0, WIDTH)), int(rng.integers(0, HEIGHT)))
        cv2.circle(img, p, int(rng.integers(4, 30)), colour, -1)
    return img


def displaced_view(goal, angle, t):
    """The plane seen from a camera with X_current = R X_goal + t (R about the camera y)."""
    c, s = np.cos(angle), np.sin(angle)
    R = np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    n = np.array([0.0, 0.0, 1.0])
    H = K @ (R + np.outer(t, n) / PLANE_DEPTH) @ np.linalg.inv(K)
    color = cv2.warpPerspective(goal, H, (WIDTH, HEIGHT))
    # depth: ray-plane intersection in the current frame (normal R n, offset d + (R n).t)
    n_c = R @ n
    d_c = PLANE_DEPTH + n_c @ t
    u, v = np.meshgrid(np.arange(WIDTH), np.arange(HEIGHT))
    rays = np.stack([(u - K[0, 2]) / F, (v - K[1, 2]) / F, np.ones_like(u, dtype=float)], -1)
    depth = (d_c / (rays @ n_c)).astype(np.float32)
    depth[color.sum(axis=2) == 0] = 0.0
    return color, depth


def write_view(views_dir, view_id, color):
    d = os.path.join(views_dir, view_id)
    os.makedirs(d)
    cv2.imwrite(os.path.join(d, "color.png"), color)
    cv2.imwrite(os.path.join(d, "depth.png"), np.full((HEIGHT, WIDTH), 600, np.uint16))
    fs = cv2.FileStorage(os.path.join(d, "view.yml"), cv2.FILE_STORAGE_WRITE)
    fs.write("width", WIDTH)
    fs.write("height", HEIGHT)
    fs.write("K", K)
    fs.write("T_base_camera", np.eye(4))
    fs.write("depth_scale", 0.001)
    fs.write("frame_id", "camera_color_optical_frame")
    fs.write("task", "test")
    fs.write("view_id", view_id)
    fs.release()


def image_msg(array, encoding, stamp):
    msg = Image(height=array.shape[0], width=array.shape[1], encoding=encoding)
    msg.header.stamp = stamp
    msg.header.frame_id = "camera_color_optical_frame"
    msg.step = array.strides[0]
    msg.data = array.tobytes()
    return msg


class Camera(threading.Thread):
    def __init__(self, color, depth):
        super().__init__(daemon=True)
        self.color, self.depth = color, depth
        self.encoding = "bgr8"
        self.info_pub = rospy.Publisher("/camera/color/camera_info", CameraInfo, queue_size=2)
        self.color_pub = rospy.Publisher("/camera/color/image_raw", Image, queue_size=2)
        self.depth_pub = rospy.Publisher(
            "/camera/aligned_depth_to_color/image_raw", Image, queue_size=2
        )

    def run(self):
        info = CameraInfo(width=WIDTH, height=HEIGHT, K=K.flatten().tolist())
        while not rospy.is_shutdown():
            stamp = rospy.Time.now()
            info.header.stamp = stamp
            color = self.color if self.encoding == "bgr8" else self.color[:, :, 0].copy()
            try:
                self.info_pub.publish(info)
                self.depth_pub.publish(image_msg(self.depth, "32FC1", stamp))
                self.color_pub.publish(image_msg(color, self.encoding, stamp))
            except rospy.ROSException:  # topics closed at shutdown
                return
            time.sleep(1.0 / 15.0)


class IbvsNodeletTest(unittest.TestCase):
    def setUp(self):
        self.views_dir = tempfile.mkdtemp(prefix="obs_ibvs_views_")
        goal = texture()
        write_view(self.views_dir, "goal", goal)
        color, depth = displaced_view(goal, 0.05, np.array([0.03, -0.02, 0.05]))
        self.state = None
        self.velocities = None
        rospy.Subscriber("/controller/state", ControllerState, self.on_state, queue_size=10)
        rospy.Subscriber("/wam/jnt_vel_cmd", rospy.AnyMsg, self.on_velocity, queue_size=10)
        self.command_pub = rospy.Publisher("/supervisor/command", ControllerCommand, queue_size=1)
        self.driver = FakeDriver(500.0)
        self.driver.start()
        self.camera = Camera(color, depth)
        self.camera.start()
        rospy.set_param("/controller/views_dir", self.views_dir)
        rospy.set_param("/controller/image_timeout", 0.5)
        rospy.wait_for_service("/manager/load_nodelet", 30.0)
        load = rospy.ServiceProxy("/manager/load_nodelet", NodeletLoad)
        remap_from = ["joint_states", "wrench", "command", "camera_info", "color_image"]
        remap_to = ["/wam/joint_states", "/supervisor/wrench", "/supervisor/command"]
        remap_to += ["/camera/color/camera_info", "/camera/color/image_raw"]
        remap_from += ["depth_image", "jnt_vel_cmd"]
        remap_to += ["/camera/aligned_depth_to_color/image_raw", "/wam/jnt_vel_cmd"]
        ok = load(
            name="/controller",
            type="online_behavior_selection/ControllerNodelet",
            remap_source_args=["/" + r for r in remap_from],
            remap_target_args=remap_to,
            my_argv=[],
            bond_id="",
        ).success
        self.assertTrue(ok, "load_nodelet failed")
        self.command_timer = rospy.Timer(rospy.Duration(0.1), self.send_command)

    def tearDown(self):
        shutil.rmtree(self.views_dir, ignore_errors=True)

    def send_command(self, _event):
        cmd = ControllerCommand(sequence=1, state="free space", controller="ibvs_pregrasp")
        cmd.type = ControllerCommand.IBVS
        cmd.target_view = "goal"
        cmd.servo_gain = 0.5
        self.command_pub.publish(cmd)

    def on_state(self, msg):
        self.state = msg

    def on_velocity(self, msg):
        self.velocities = joint_velocities(msg)

    def wait_for(self, predicate, seconds, what):
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline and not rospy.is_shutdown():
            if predicate():
                return
            time.sleep(0.02)
        self.fail(f"timed out after {seconds} s waiting for {what}; last state: {self.state}")

    def running_ibvs(self):
        s = self.state
        return s is not None and not s.holding and s.type == ControllerCommand.IBVS

    def test_ibvs_runs_on_rendered_images_and_holds_without_them(self):
        self.wait_for(self.running_ibvs, 40.0, "IBVS running")
        time.sleep(0.5)
        rospy.loginfo(
            "IBVS pixel error %.1f px, joint velocities %s", self.state.error_norm, self.velocities
        )
        self.assertGreater(self.state.error_norm, 5.0)
        self.assertLess(self.state.error_norm, 200.0)
        self.assertGreater(max(abs(v) for v in self.velocities), 1e-3)
        self.assertEqual(self.state.active_controller, "ibvs_pregrasp")

        self.camera.encoding = "mono8"  # rejected: colour must be bgr8/rgb8
        self.wait_for(lambda: self.state.holding, 3.0, "hold on rejected images")
        self.assertIn("images stale", self.state.hold_reason)
        self.assertEqual(max(abs(v) for v in self.velocities), 0.0)

        self.camera.encoding = "bgr8"
        self.wait_for(self.running_ibvs, 5.0, "IBVS resuming with good images")


if __name__ == "__main__":
    rospy.init_node("controller_ibvs_test")
    rostest.rosrun("online_behavior_selection", "controller_ibvs", IbvsNodeletTest)
