"""The driver emulation: exactly the interface of wam_node (and of the FT sensor's and the hand's
drivers), on the world.

Publishes /wam/joint_states and /wam/pose (500 Hz), /fts/fts_states (geometry_msgs/Wrench, the
hand's load in the sensor frame, untared like a real sensor) and optionally
/fts/wrench_stamped. Subscribes /wam/jnt_vel_cmd (wam_msgs/RTJointVel by name and MD5) and
/hand/inflation; serves /wam/go_home, /wam/hold_joint_pos, /wam/joint_move. What the driver does
with them (streaming, holding, moves, clamping) is the pure DriverRules (driver_rules.py).

Commands and service calls arrive on rospy's threads and are queued; the physics loop applies
them at the start of its next step (apply_pending), so a command counts from a step boundary.
"""

import math
import threading

import numpy as np
import rospy
from geometry_msgs.msg import PoseStamped, Wrench, WrenchStamped
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64
from std_srvs.srv import Empty, EmptyResponse

from online_behavior_selection.msg import RTJointVel
from online_behavior_selection.simulation.driver_rules import DriverRules
from online_behavior_selection.simulation.ft_sensor import FtSensorModel
from online_behavior_selection.simulation.model_builder import ARM_JOINT_NAMES
from online_behavior_selection.simulation.ros_helpers import (
    SYNCHRONOUS,
    pose_msg,
    synchronous_publishers,
)
from online_behavior_selection.srv import Hold, HoldResponse, JointMove, JointMoveResponse


class WamRTJointVel(RTJointVel):
    """Same definition and MD5 as the driver's message, under the driver's type name."""

    _type = "wam_msgs/RTJointVel"


class WamHold(Hold):
    _type = "wam_srvs/Hold"


class WamJointMove(JointMove):
    _type = "wam_srvs/JointMove"


class DriverInterface:
    """world: the running World; params: its WorldParams; seed: the FT noise's; on_command(msg):
    called for every command received (the lockstep server counts them); throttle: a
    WallThrottle for the warnings about ignored commands."""

    def __init__(self, world, params, seed, on_command, publish_wrench_stamped, throttle):
        self.world = world
        self.params = params
        self.dt = world.model.opt.timestep
        self.on_command = on_command
        self.publish_wrench_stamped = publish_wrench_stamped
        self.throttle = throttle
        self.rules = DriverRules(
            7, params.robot.velocity_limit, params.robot.joint_move_speed, world.arm_q()
        )
        self.ft = FtSensorModel(params.ft_sensor, seed)
        self.bad_inflation = 0
        self.lock = threading.Lock()
        self.pending = []  # (kind, payload) from callbacks, applied at the next step

        with synchronous_publishers():
            self.pub_js = rospy.Publisher("/wam/joint_states", JointState, **SYNCHRONOUS)
            self.pub_pose = rospy.Publisher("/wam/pose", PoseStamped, **SYNCHRONOUS)
            self.pub_ft = rospy.Publisher("/fts/fts_states", Wrench, **SYNCHRONOUS)
            self.pub_fts = rospy.Publisher("/fts/wrench_stamped", WrenchStamped, **SYNCHRONOUS)
        rospy.Subscriber(
            "/wam/jnt_vel_cmd", WamRTJointVel, self._on_jnt_vel, queue_size=50, tcp_nodelay=True
        )
        rospy.Subscriber(
            "/hand/inflation", Float64, self._on_inflation, queue_size=10, tcp_nodelay=True
        )
        rospy.Service("/wam/go_home", Empty, self._srv_home)
        rospy.Service("/wam/hold_joint_pos", WamHold, self._srv_hold)
        rospy.Service("/wam/joint_move", WamJointMove, self._srv_move)

    def counts(self):
        """The driver's counts of ignored, first-of-mode and clamped commands, for diagnostics."""
        return {**self.rules.counts, "bad_inflation": self.bad_inflation}

    # -- callbacks (rospy's threads): queue for the physics loop -----------------------------
    def _on_jnt_vel(self, msg):
        with self.lock:
            self.pending.append(("vel", list(msg.velocities)))
        self.on_command(msg)

    def _on_inflation(self, msg):
        with self.lock:
            self.pending.append(("inflation", msg.data))
        self.on_command(msg)

    def _srv_home(self, _req):
        with self.lock:
            self.pending.append(("move", list(self.params.robot.home)))
        return EmptyResponse()

    def _srv_hold(self, req):
        with self.lock:
            self.pending.append(("hold", bool(req.hold)))
        return HoldResponse()

    def _srv_move(self, req):
        with self.lock:
            self.pending.append(("move", list(req.joints)))
        return JointMoveResponse()

    # -- the physics loop --------------------------------------------------------------------
    def apply_pending(self, t):
        """Apply what arrived since the last step, in arrival order, at time t."""
        with self.lock:
            pending, self.pending = self.pending, []
        q = self.world.arm_q()
        for kind, payload in pending:
            if kind == "vel":
                why = self.rules.joint_velocity(t, q, payload)
                if why:
                    self.throttle.warn("vel", f"wam_sim: /wam/jnt_vel_cmd ignored: {why}")
            elif kind == "move":
                why = self.rules.joint_move(t, q, payload)
                if why:
                    rospy.logwarn(f"wam_sim: /wam/joint_move ignored: {why}")
            elif kind == "hold":
                self.rules.hold(q, payload)
            elif kind == "inflation":
                if not math.isfinite(payload):
                    self.bad_inflation += 1
                    self.throttle.warn("infl", f"wam_sim: /hand/inflation ignored: {payload}")
                    continue
                if not 0.0 <= payload <= 1.0:
                    self.throttle.warn(
                        "clip", f"wam_sim: /hand/inflation {payload} clipped to [0, 1]"
                    )
                self.world.set_inflation(payload)

    def drive(self, t):
        """The arm's reference for the step from t: what the driver's rules make of the stream,
        a move or a hold."""
        w = self.world
        q_ref, qd_ref, free = self.rules.reference(t, w.arm_q(), self.dt)
        w.set_arm_reference(q_ref, qd_ref, free, self.rules.streaming)

    def publish_samples(self, stamp, silenced, ft_bias, wrench=None):
        """Publish the 500 Hz samples, but those of the `silenced` topics (joint_states, pose,
        fts); returns the FT sample (pass it back to repeat it)."""
        w = self.world
        if "joint_states" not in silenced:
            js = JointState()
            js.header.stamp = stamp
            js.name = ARM_JOINT_NAMES
            js.position = w.arm_q().tolist()
            js.velocity = w.arm_qd().tolist()
            js.effort = w.arm_effort().tolist()
            self.pub_js.publish(js)
        if "pose" not in silenced:
            ps = PoseStamped()
            ps.header.stamp = stamp  # wam_node leaves frame_id empty; it is wam/base_link
            ps.pose = pose_msg(*w.tool_pose_in_base())
            self.pub_pose.publish(ps)
        if wrench is None:  # a new sample draws noise; a repeated one must not (determinism)
            force, torque = w.ft_load()
            self.ft.scripted_bias = ft_bias
            wrench = self.ft.measure(force, torque, self.dt)
        if "fts" not in silenced:
            msg = Wrench()
            msg.force.x, msg.force.y, msg.force.z = (float(v) for v in wrench[:3])
            msg.torque.x, msg.torque.y, msg.torque.z = (float(v) for v in wrench[3:])
            self.pub_ft.publish(msg)
            if self.publish_wrench_stamped:
                stamped = WrenchStamped()
                stamped.header.stamp = stamp
                stamped.header.frame_id = "wam/ft_sensor_link"
                stamped.wrench = msg
                self.pub_fts.publish(stamped)
        return wrench

    def repeater(self, stamp):
        """A function that publishes the samples of `stamp` (the start-up handshake repeats them),
        the FT sample drawn once: a repeat must not draw noise again."""
        wrench = None

        def repeat():
            nonlocal wrench
            wrench = self.publish_samples(stamp, set(), np.zeros(6), wrench)

        return repeat
