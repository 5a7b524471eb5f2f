"""rospy helpers of the simulator's modules: warnings throttled on the wall clock, synchronous
publishing, and a MuJoCo pose as a message."""

import contextlib
import math
import time
import warnings

import rospy
from geometry_msgs.msg import Pose

# Publisher keywords for the 500 Hz topics and /clock: no queue (queue_size None), so no queue
# thread and no thread switch per message, which is most of the per-step cost in rospy, and a
# step's samples are on the wire before the simulator waits for acks.
SYNCHRONOUS = {"queue_size": None, "tcp_nodelay": True}


@contextlib.contextmanager
def synchronous_publishers():
    """Create SYNCHRONOUS publishers inside: rospy warns about queue_size None; here it is meant."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        yield


class WallThrottle:
    """At most one message per key every `period` wall seconds (rospy throttles on sim time,
    which can crawl, or stand still while the simulator waits)."""

    def __init__(self, period):
        self.period = period
        self.last = {}

    def warn(self, key, text):
        now = time.monotonic()
        if now - self.last.get(key, -math.inf) >= self.period:
            self.last[key] = now
            rospy.logwarn(text)


def pose_msg(pos, quat_wxyz):
    """geometry_msgs/Pose of a position and a MuJoCo (w, x, y, z) quaternion."""
    p = Pose()
    p.position.x, p.position.y, p.position.z = (float(v) for v in pos)
    p.orientation.w, p.orientation.x, p.orientation.y, p.orientation.z = (
        float(v) for v in quat_wxyz
    )
    return p
