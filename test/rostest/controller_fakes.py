"""Fakes shared by the controller rostests: a driver streaming joint states and a tared wrench."""

import struct
import threading
import time

import rospy
from geometry_msgs.msg import WrenchStamped
from online_behavior_selection.msg import ControllerCommand
from sensor_msgs.msg import JointState

JOINTS = [f"wam_j{i}" for i in range(1, 8)]
Q_WORKING = [0.0, 0.6, 0.0, 1.9, 0.0, -0.9, 0.0]


class FakeDriver(threading.Thread):
    """Joint states (held still) and a zero wrench in wam/tool at a fixed rate while `enabled`."""

    def __init__(self, rate):
        super().__init__(daemon=True)
        self.period = 1.0 / rate
        self.enabled = True
        self.bad_wrench = False  # publish NaN wrenches (to be rejected)
        self.bad_names = False  # publish joint states with a wrong joint name (to be rejected)
        self.last_publish = 0.0
        self.joint_pub = rospy.Publisher("/wam/joint_states", JointState, queue_size=5)
        self.wrench_pub = rospy.Publisher("/supervisor/wrench", WrenchStamped, queue_size=5)

    def run(self):
        js = JointState(name=JOINTS, position=Q_WORKING, velocity=[0.0] * 7, effort=[0.0] * 7)
        wrench = WrenchStamped()
        wrench.header.frame_id = "wam/tool"
        bad_names = ["wam_j1", "wam_j2", "wam_j3", "wam_j4", "wam_j5", "wam_j6", "joint7"]
        next_time = time.monotonic()
        while not rospy.is_shutdown():
            now = rospy.Time.now()
            wrench.header.stamp = now
            wrench.wrench.force.z = float("nan") if self.bad_wrench else 0.0
            js.name = bad_names if self.bad_names else JOINTS
            try:
                self.wrench_pub.publish(wrench)
                if self.enabled:
                    js.header.stamp = now
                    self.joint_pub.publish(js)
                    self.last_publish = time.monotonic()
            except rospy.ROSException:  # topics closed at shutdown
                return
            next_time += self.period
            time.sleep(max(0.0, next_time - time.monotonic()))


def approach_command(speed):
    """The supervisor's command of an impedance approach along tool z at `speed` m/s."""
    cmd = ControllerCommand()
    cmd.header.stamp = rospy.Time.now()
    cmd.sequence = 1
    cmd.state = "pre-grasp"
    cmd.controller = "approach"
    cmd.type = ControllerCommand.IMPEDANCE
    cmd.motion_direction.z = 1.0
    cmd.speed = speed
    return cmd


def joint_velocities(msg):
    """wam_msgs/RTJointVel's float32[] velocities from an AnyMsg: uint32 length, then
    little-endian floats."""
    (n,) = struct.unpack_from("<I", msg._buff, 0)
    return struct.unpack_from(f"<{n}f", msg._buff, 4)
