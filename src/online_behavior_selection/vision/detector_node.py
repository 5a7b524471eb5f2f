"""ROS node `ball_detector`: colour + aligned depth + camera_info -> BallDetections.

Topics: /camera/color/image_raw, /camera/aligned_depth_to_color/image_raw (16UC1 mm or 32FC1 m),
/camera/color/camera_info in; /ball_detector/balls (online_behavior_selection/BallDetections)
out, positions in the image's optical frame. Unusable input publishes nothing for that frame,
is counted and warned (throttled); it never stops the node.

Private parameters: histogram_file (required, .npz from `record_views histogram`), use_depth
(true), sync_slop_s (0.02), lockstep (false; true: a frame node of the simulator's lockstep,
doc/interfaces.md: ack every frame on /lockstep/frame_ack once its detections are published, and
say "ready" with stamp 0 until the first frame), and the detector parameters of
config/vision/ball_detector.yaml (see BallDetectorParams).
"""

from __future__ import annotations

import sys
import warnings
from collections import Counter
from dataclasses import asdict, dataclass

import numpy as np

from .ball_detector import BallDetector, BallDetectorParams, load_histogram
from .errors import VisionChecker, VisionError

# Lockstep publishes synchronously (queue_size=None) on purpose; rospy warns about it.
warnings.filterwarnings("ignore", message="The publisher should be created with an explicit")

NODE_KEYS = {"histogram_file": "", "use_depth": True, "sync_slop_s": 0.02, "lockstep": False}


@dataclass
class NodeConfig:
    histogram_file: str
    use_depth: bool
    sync_slop_s: float
    lockstep: bool
    detector: BallDetectorParams


def parse_config(private: dict, source: str = "~") -> NodeConfig:
    """All private parameters, validated in one place (pure, testable without ROS)."""
    c = VisionChecker(source, private)
    values = dict(NODE_KEYS)
    path = private.get("histogram_file", "")
    if not isinstance(path, str) or path == "":
        c.fail("histogram_file", path, "need the path of a ball histogram (.npz)")
    values["histogram_file"] = path
    c.used.add("histogram_file")
    for key in ("use_depth", "lockstep"):
        if key in private:
            values[key] = c.flag(key)
    if "sync_slop_s" in private:
        values["sync_slop_s"] = slop = c.number("sync_slop_s", 0.0, 1.0)
        if not 0 < slop < 1:
            c.fail("sync_slop_s", private["sync_slop_s"], "must be in (0, 1) s")
    detector_keys = set(asdict(BallDetectorParams())) & set(private)
    c.used |= detector_keys
    c.finish()  # unknown parameters
    detector = BallDetectorParams.from_dict({k: private[k] for k in detector_keys}, source)
    return NodeConfig(detector=detector, **values)


class BallDetectorNode:
    def __init__(self, config: NodeConfig):
        import message_filters
        import rospy
        from cv_bridge import CvBridge
        from sensor_msgs.msg import CameraInfo, Image

        from online_behavior_selection.lockstep_client import LockstepClient
        from online_behavior_selection.msg import BallDetections

        self.config = config
        self.detector = BallDetector(load_histogram(config.histogram_file), config.detector)
        self.bridge = CvBridge()
        self.K = None
        self.rejected: Counter = Counter()
        self.frames = 0
        self.published = 0  # detection sets (lockstep: the frame ack's seq)
        # Lockstep: synchronous publishing (queue_size None), so the detections are written to
        # the controller's socket before the frame ack is written to the simulator's.
        queue = None if config.lockstep else 5
        self.pub = rospy.Publisher("/ball_detector/balls", BallDetections, queue_size=queue)
        self.lockstep = LockstepClient(frames=config.lockstep)
        self.image_subs = []
        rospy.Subscriber("/camera/color/camera_info", CameraInfo, self.on_info, queue_size=2)
        colour_topic = "/camera/color/image_raw"
        if config.use_depth:
            colour = message_filters.Subscriber(colour_topic, Image, queue_size=5)
            depth = message_filters.Subscriber(
                "/camera/aligned_depth_to_color/image_raw", Image, queue_size=5
            )
            self.image_subs = [colour.sub, depth.sub]
            sync = message_filters.ApproximateTimeSynchronizer(
                [colour, depth], 10, config.sync_slop_s
            )
            sync.registerCallback(self.on_images)
        else:
            self.image_subs = [
                rospy.Subscriber(
                    colour_topic, Image, lambda c: self.on_images(c, None), queue_size=5
                )
            ]
        # "ready" once no frame would be missed: subscribed to a publisher of each image topic,
        # camera_info received
        self.lockstep.announce_ready(lambda: self.frames > 0, self._ready_for_frames)

    def _ready_for_frames(self) -> bool:
        return self.K is not None and all(s.get_num_connections() > 0 for s in self.image_subs)

    def on_info(self, msg):
        K = np.array(msg.K, float).reshape(3, 3)
        self.K = K if K[0, 0] > 0 and K[1, 1] > 0 else None

    def _reject(self, reason: str) -> None:
        import rospy

        self.rejected[reason] += 1
        total = sum(self.rejected.values())
        rospy.logwarn_throttle(
            5.0, f"ball_detector: frame without evidence ({reason}); {total} so far"
        )

    def on_images(self, colour_msg, depth_msg):
        self.frames += 1
        try:
            self._process(colour_msg, depth_msg)
        finally:
            # seq: the detection sets published so far; the controller waits for them before
            # acking the frame itself (doc/interfaces.md, Frames)
            self.lockstep.ack_frame(colour_msg.header.stamp, seq=self.published)

    def _process(self, colour_msg, depth_msg):
        from geometry_msgs.msg import Point

        from online_behavior_selection.msg import BallDetection, BallDetections

        if colour_msg.encoding not in ("bgr8", "rgb8", "bgra8", "rgba8"):
            return self._reject(f"colour encoding {colour_msg.encoding!r}")
        if self.K is None:
            return self._reject("no valid camera_info yet")
        try:
            image = self.bridge.imgmsg_to_cv2(colour_msg, "bgr8")
            depth = None
            if depth_msg is not None:
                if depth_msg.encoding not in ("16UC1", "mono16", "32FC1"):
                    return self._reject(f"depth encoding {depth_msg.encoding!r}")
                depth = self.bridge.imgmsg_to_cv2(depth_msg)
        except Exception as e:  # cv_bridge raises CvBridgeError, TypeError on bad buffers
            return self._reject(f"undecodable image ({type(e).__name__})")
        balls = self.detector.detect(image, depth, self.K)
        if balls is None:
            return self._reject(self.detector.last_rejection)
        out = BallDetections(header=colour_msg.header)
        for b in balls:
            out.balls.append(
                BallDetection(
                    u=b.u, v=b.v, radius_px=b.radius_px, position=Point(*b.position), score=b.score
                )
            )
        self.pub.publish(out)
        self.published += 1


def main() -> None:
    import rospy

    rospy.init_node("ball_detector")
    try:
        config = parse_config(rospy.get_param("~", {}), rospy.get_name())
        BallDetectorNode(config)
    except VisionError as e:
        rospy.logfatal(str(e))
        print(f"ball_detector: {e}", file=sys.stderr)
        sys.exit(1)
    rospy.spin()
