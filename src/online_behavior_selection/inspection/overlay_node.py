"""camera_overlay: the colour image with ball blobs, the belief and the controller's state.

In: `image` (sensor_msgs/Image rgb8/bgr8, remap to /camera/color/image_raw), /ball_detector/balls,
/controller/ibvs_features, /supervisor/belief, /controller/state. Out: ~image (Image, same
encoding), at most ~max_rate Hz (default 10). The ball detections and IBVS features drawn are those
stamped nearest the frame (within 0.2 s); the nodelet publishes features only while IBVS runs and
someone subscribes.
"""

from __future__ import annotations

import collections
import sys

import numpy as np
import rospy
from cv_bridge import CvBridge
from sensor_msgs.msg import Image

from online_behavior_selection.msg import BallDetections, Belief, ControllerState, IbvsFeatures

from .image_codec import RateLimiter
from .overlay import BallBlob, draw_overlay, status_lines

CONTROLLER_TYPES = {0: "HOLD", 1: "IBVS", 2: "BALL_SERVO", 3: "IMPEDANCE"}  # ControllerCommand


def _nearest(messages, stamp, within=0.2):
    """The message of `messages` stamped nearest `stamp`, if within `within` s."""
    best = min(list(messages), key=lambda m: abs((m.header.stamp - stamp).to_sec()), default=None)
    if best is None or abs((best.header.stamp - stamp).to_sec()) >= within:
        return None
    return best


class OverlayNode:
    def __init__(self):
        rate = rospy.get_param("~max_rate", 10.0)
        if isinstance(rate, bool) or not isinstance(rate, int | float) or not rate > 0:
            rospy.logfatal(f"{rospy.get_name()}/max_rate: must be a number > 0 Hz (got {rate!r})")
            sys.exit(1)
        self.limiter = RateLimiter(1.0 / float(rate))
        self.bridge = CvBridge()
        # detections run at the camera rate, recorded frames may be thinned: match by stamp
        self.balls = collections.deque(maxlen=60)
        self.features = collections.deque(maxlen=60)
        self.belief, self.state = None, None
        self.pub = rospy.Publisher("~image", Image, queue_size=2)
        rospy.Subscriber("/ball_detector/balls", BallDetections, self.balls.append, queue_size=10)
        rospy.Subscriber(
            "/controller/ibvs_features", IbvsFeatures, self.features.append, queue_size=10
        )
        rospy.Subscriber("/supervisor/belief", Belief, self._set("belief"), queue_size=2)
        rospy.Subscriber("/controller/state", ControllerState, self._set("state"), queue_size=2)
        rospy.Subscriber("image", Image, self._on_image, queue_size=1, buff_size=2**24)

    def _set(self, name):
        return lambda msg: setattr(self, name, msg)

    def _on_image(self, msg: Image):
        if msg.encoding not in ("rgb8", "bgr8") or not self.limiter.accept(
            msg.header.stamp.to_sec()
        ):
            return
        pixels = self.bridge.imgmsg_to_cv2(msg)
        balls, pairs = [], []
        nearest = _nearest(self.balls, msg.header.stamp)
        if nearest is not None:
            balls = [BallBlob(d.u, d.v, d.radius_px, d.score) for d in nearest.balls]
        feats = _nearest(self.features, msg.header.stamp)
        if feats is not None:
            # arrays of unequal length (a malformed message) are cut to the shortest
            current = zip(feats.u, feats.v, strict=False)
            goals = zip(feats.goal_u, feats.goal_v, strict=False)
            pairs = [
                (c, g)
                for c, g in zip(current, goals, strict=False)
                if np.all(np.abs(np.r_[c, g]) < 1e5)  # finite and within what OpenCV can draw
            ]
        map_state = prob = selected = ctrl = None
        if self.belief is not None:
            bel = self.belief
            map_state, selected = bel.map_state, bel.active_controller
            if bel.map_state in bel.states:
                prob = float(np.asarray(bel.probabilities)[list(bel.states).index(bel.map_state)])
        if self.state is not None:
            s = self.state
            kind = CONTROLLER_TYPES.get(s.type, str(s.type))
            ctrl = f"{kind} {s.active_controller} err {s.error_norm:.3g}"
            if s.holding:
                ctrl += f" HOLD: {s.hold_reason}"
        out = draw_overlay(
            pixels,
            balls,
            pairs,
            status_lines(map_state, prob, selected, ctrl),
            is_rgb=msg.encoding == "rgb8",
        )
        img = self.bridge.cv2_to_imgmsg(out, encoding=msg.encoding)
        img.header = msg.header
        self.pub.publish(img)


def main():
    rospy.init_node("camera_overlay")
    OverlayNode()
    rospy.spin()
