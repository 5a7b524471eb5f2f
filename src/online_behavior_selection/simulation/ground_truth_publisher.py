"""Ground truth on ROS, for the evaluation and rviz only (never for control): the topics under
/sim/ground_truth/ at 50 Hz of sim time and the world's TF (world -> wam/base_link and cabinet,
static; world -> drawer). The rules it publishes (removed, phase) are ground_truth.py's.
"""

import rospy
import tf2_ros
from geometry_msgs.msg import PoseArray, PoseStamped, TransformStamped
from std_msgs.msg import Float64, Int32, Int32MultiArray, String

from online_behavior_selection.simulation import ground_truth
from online_behavior_selection.simulation.ros_helpers import pose_msg

GROUND_TRUTH_PERIOD = 0.02  # s of sim time (50 Hz)


def transform_msg(parent, child, pos, quat_wxyz, stamp):
    t = TransformStamped()
    t.header.stamp = stamp
    t.header.frame_id = parent
    t.child_frame_id = child
    t.transform.translation.x, t.transform.translation.y, t.transform.translation.z = (
        float(v) for v in pos
    )
    q = t.transform.rotation
    q.w, q.x, q.y, q.z = (float(v) for v in quat_wxyz)
    return t


class GroundTruthPublisher:
    def __init__(self, world):
        self.world = world
        self.next_sample = 0.0
        gt = "/sim/ground_truth/"
        self.pub_open = rospy.Publisher(gt + "drawer_opening", Float64, queue_size=5)
        self.pub_balls = rospy.Publisher(gt + "ball_poses", PoseArray, queue_size=5)
        self.pub_removed = rospy.Publisher(gt + "balls_removed", Int32, queue_size=5)
        self.pub_removed_ids = rospy.Publisher(
            gt + "balls_removed_ids", Int32MultiArray, queue_size=5
        )
        self.pub_phase = rospy.Publisher(gt + "phase", String, queue_size=5)
        self.pub_drawer_pose = rospy.Publisher(gt + "drawer_pose", PoseStamped, queue_size=5)
        self.tf_static = tf2_ros.StaticTransformBroadcaster()
        self.tf = tf2_ros.TransformBroadcaster()
        w = world
        base_pos, base_quat = w.data.xpos[w.base_body], w.data.xquat[w.base_body]
        cab_pos, cab_quat = w.data.xpos[w.cabinet_body], w.data.xquat[w.cabinet_body]
        self.tf_static.sendTransform(
            [
                transform_msg("world", "wam/base_link", base_pos, base_quat, rospy.Time(0)),
                transform_msg("world", "cabinet", cab_pos, cab_quat, rospy.Time(0)),
            ]
        )

    def due(self, t):
        """Whether a sample is due at t (every GROUND_TRUTH_PERIOD of sim time)."""
        return t >= self.next_sample - 1e-9

    def publish(self, stamp, contacts, removed):
        """The sample that is due: contacts a ground_truth.ContactSummary of now, removed the
        balls out of the drawer now (ground_truth.balls_removed)."""
        w = self.world
        self.pub_open.publish(Float64(w.drawer_opening()))
        arr = PoseArray()
        arr.header.stamp = stamp
        arr.header.frame_id = "world"
        arr.poses = [
            pose_msg(p, q) for p, q in zip(w.ball_positions(), w.ball_quats(), strict=True)
        ]
        self.pub_balls.publish(arr)
        self.pub_removed.publish(Int32(len(removed)))
        self.pub_removed_ids.publish(Int32MultiArray(data=removed))
        self.pub_phase.publish(String(ground_truth.phase(w, contacts)))
        dpos, dquat = w.data.xpos[w.drawer_body], w.data.xquat[w.drawer_body]
        dp = PoseStamped()
        dp.header.stamp = stamp
        dp.header.frame_id = "world"
        dp.pose = pose_msg(dpos, dquat)
        self.pub_drawer_pose.publish(dp)
        self.tf.sendTransform(transform_msg("world", "drawer", dpos, dquat, stamp))
        self.next_sample += GROUND_TRUTH_PERIOD
