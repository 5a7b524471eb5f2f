"""The real-robot modes of `record_views` (rospy): labelled bags, goal views, ball patches.

The camera pose is looked up in tf (base frame -> the image's optical frame) at each image's
stamp; images whose pose is unknown are recorded without a pose message and counted.
"""

from __future__ import annotations

import os
import time

import numpy as np

from ..common.geometry import matrix_to_quaternion, pose_matrix
from .bag_io import DEFAULT_LABEL_TOPIC, DEFAULT_POSE_TOPIC
from .errors import VisionDataError
from .patches import centre_patch, write_png_atomic
from .views import GoalView, write_goal_view


class _Camera:
    """Latest colour (+ depth, camera_info) and the camera pose from tf."""

    def __init__(self, args, need_depth: bool):
        import message_filters
        import rospy
        import tf2_ros
        from cv_bridge import CvBridge
        from sensor_msgs.msg import CameraInfo, Image

        self.args, self.bridge = args, CvBridge()
        self.buffer = tf2_ros.Buffer(rospy.Duration(30.0))
        self.listener = tf2_ros.TransformListener(self.buffer)
        self.info = None
        self.latest = None
        rospy.Subscriber(args.info_topic, CameraInfo, self._on_info, queue_size=1)
        if need_depth:
            colour = message_filters.Subscriber(args.image_topic, Image)
            depth = message_filters.Subscriber(args.depth_topic, Image)
            sync = message_filters.ApproximateTimeSynchronizer([colour, depth], 5, 0.02)
            sync.registerCallback(lambda c, d: setattr(self, "latest", (c, d)))
        else:
            rospy.Subscriber(args.image_topic, Image, lambda c: setattr(self, "latest", (c, None)))

    def _on_info(self, msg):
        self.info = msg

    def pose(self, image_msg):
        import rospy

        frame = self.args.camera_frame or image_msg.header.frame_id
        try:
            tf = self.buffer.lookup_transform(
                self.args.base_frame, frame, image_msg.header.stamp, rospy.Duration(0.2)
            )
        except Exception as e:  # tf2 raises several unrelated exception types
            rospy.logwarn_throttle(5.0, f"record_views: no camera pose {frame}: {e}")
            return None
        try:
            return pose_matrix(tf.transform)
        except ValueError as e:  # a zero rotation published into tf
            rospy.logwarn_throttle(5.0, f"record_views: camera pose {frame}: {e}")
            return None


def run_live(args) -> None:
    import rospy

    rospy.init_node("record_views", anonymous=True)
    if args.mode == "live":
        _record_bag(args)
    elif args.mode == "goal-view":
        _record_goal_view(args)
    elif args.mode == "patches":
        _record_patches(args)


def _record_bag(args) -> None:
    import rosbag
    import rospy
    from geometry_msgs.msg import PoseStamped
    from std_msgs.msg import String

    if not args.label and not args.label_topic:
        raise VisionDataError("record_views live: give --label or --label-topic")
    camera = _Camera(args, need_depth=False)
    label = {"value": args.label}
    if args.label_topic:
        rospy.Subscriber(args.label_topic, String, lambda m: label.update(value=m.data.strip()))
    partial = args.bag + ".partial"
    bag = rosbag.Bag(partial, "w")
    written, last_label, last_stamp, no_pose = {}, None, None, 0
    period = rospy.Duration(1.0 / args.rate)
    rospy.loginfo(f"record_views: recording to {args.bag}; Ctrl-C to stop")
    try:
        while not rospy.is_shutdown():
            try:
                rospy.sleep(0.01)
            except rospy.ROSInterruptException:  # Ctrl-C: finish the bag below
                break
            if camera.latest is None:
                continue
            msg, _ = camera.latest
            stamp = msg.header.stamp
            if last_stamp is not None and stamp - last_stamp < period:
                continue
            last_stamp = stamp
            current = label["value"]
            if current != last_label:
                bag.write(DEFAULT_LABEL_TOPIC, String(current), stamp - rospy.Duration(1e-6))
                last_label = current
            if not current:
                continue  # paused: the user moves to the next view set
            if args.compressed:
                image = camera.bridge.imgmsg_to_cv2(msg, "bgr8")
                out = camera.bridge.cv2_to_compressed_imgmsg(image, "jpg")
                out.header = msg.header
                bag.write(args.image_topic, out, stamp)
            else:
                bag.write(args.image_topic, msg, stamp)
            T = camera.pose(msg)
            if T is None:
                no_pose += 1
            else:
                pose = PoseStamped()
                pose.header.stamp, pose.header.frame_id = stamp, args.base_frame
                p, q = pose.pose.position, pose.pose.orientation
                p.x, p.y, p.z = T[:3, 3]
                q.x, q.y, q.z, q.w = matrix_to_quaternion(T[:3, :3])
                bag.write(DEFAULT_POSE_TOPIC, pose, stamp)
            written[current] = written.get(current, 0) + 1
    finally:
        bag.close()
        os.replace(partial, args.bag)
        print(f"wrote {args.bag}: {written}; images without camera pose: {no_pose}")


def _wait_for(condition, what: str, timeout_s: float = 10.0):
    import rospy

    deadline = time.monotonic() + timeout_s
    while not condition():
        if rospy.is_shutdown() or time.monotonic() > deadline:
            raise VisionDataError(f"record_views: no {what} within {timeout_s:.0f} s")
        rospy.sleep(0.02)


def _record_goal_view(args) -> None:
    camera = _Camera(args, need_depth=True)
    _wait_for(lambda: camera.latest is not None and camera.info is not None, "colour+depth+info")
    colour_msg, depth_msg = camera.latest
    colour = camera.bridge.imgmsg_to_cv2(colour_msg, "bgr8")
    depth = camera.bridge.imgmsg_to_cv2(depth_msg)
    if depth.dtype == np.float32:  # 32FC1 metres -> 16-bit millimetres
        depth = np.nan_to_num(depth * 1000.0).clip(0, 65535).astype(np.uint16)
    T = camera.pose(colour_msg)
    if T is None:
        raise VisionDataError(f"record_views: no tf {args.base_frame} -> camera at capture")
    view = GoalView(
        colour,
        depth,
        np.array(camera.info.K, float).reshape(3, 3),
        T,
        args.task,
        args.view_id,
        frame_id=args.camera_frame or colour_msg.header.frame_id,
    )
    print(f"wrote {write_goal_view(args.views_dir, view)}")


def _record_patches(args) -> None:
    import rospy

    camera = _Camera(args, need_depth=False)
    os.makedirs(args.out_dir, exist_ok=True)
    _wait_for(lambda: camera.latest is not None, "colour image")
    for i in range(args.count):
        if rospy.is_shutdown():
            break
        image = camera.bridge.imgmsg_to_cv2(camera.latest[0], "bgr8")
        path = os.path.join(args.out_dir, f"patch_{int(time.time() * 1000)}_{i:03d}.png")
        write_png_atomic(path, centre_patch(image, args.patch_radius_px))
        rospy.loginfo(f"record_views: {path} ({i + 1}/{args.count})")
        rospy.sleep(args.period)
