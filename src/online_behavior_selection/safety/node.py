"""ROS wrapper of the safety envelope monitor (the checks are in envelope.py).

Subscribes: /wam/jnt_vel_cmd (commanded), /wam/joint_states, /wam/pose (measured),
~wrench (compensated contact wrench, default /supervisor/wrench).
Publishes: /diagnostics (one status, a count per kind), ~events (one line per violation).
Parameters it sets: ~violations (total), ~violations_by_kind, ~worst (largest excess per kind),
~events ([t, kind] of each), and the same for the entries under an external force on the hand
(envelope.py): ~external, ~external_by_kind, ~external_events - the episode runner copies them
into every trial record.
Parameters it reads: ~config (config/safety.yaml), ~joints (names, default wam_j1..wam_j7),
~robot_description_param (default robot_description).
"""

from __future__ import annotations

import math
import sys
import threading

import diagnostic_updater
import rospy
from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import PoseStamped, WrenchStamped
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from online_behavior_selection.msg import RTJointVel

from ..common.config_check import ConfigError
from .envelope import KINDS, SafetyMonitor, joint_limits_from_urdf, load_envelope

DEFAULT_JOINTS = [f"wam_j{i}" for i in range(1, 8)]


class SafetyMonitorNode:
    def __init__(self):
        config = rospy.get_param("~config", "")
        if not config:
            raise ConfigError(f"parameter {rospy.resolve_name('~config')} = '': must name a file")
        envelope = load_envelope(config)
        joints = rospy.get_param("~joints", DEFAULT_JOINTS)
        if (
            not isinstance(joints, list)
            or not joints
            or not all(isinstance(j, str) for j in joints)
        ):
            raise ConfigError(
                f"parameter {rospy.resolve_name('~joints')} = {joints!r}: "
                "must be a list of joint names"
            )
        desc_param = rospy.get_param("~robot_description_param", "robot_description")
        urdf = rospy.get_param(desc_param, None)
        if not isinstance(urdf, str):
            raise ConfigError(f"parameter {rospy.resolve_name(desc_param)} is not set")
        try:
            limits = joint_limits_from_urdf(urdf, joints)
        except ValueError as exc:
            raise ConfigError(f"parameter {rospy.resolve_name(desc_param)}: {exc}") from None
        self.monitor = SafetyMonitor(envelope, limits)
        self.lock = threading.Lock()
        self.reported_total = -1
        self.reported_external = -1
        self.pub_events = rospy.Publisher("~events", String, queue_size=50)
        self._report()
        self.updater = diagnostic_updater.Updater()
        self.updater.setHardwareID("safety_monitor")
        self.updater.add("safety envelope", self._diagnose)
        rospy.Subscriber("/wam/jnt_vel_cmd", RTJointVel, self._on_command, queue_size=1000)
        rospy.Subscriber("/wam/joint_states", JointState, self._on_joints, queue_size=1000)
        rospy.Subscriber("/wam/pose", PoseStamped, self._on_pose, queue_size=1000)
        rospy.Subscriber("wrench", WrenchStamped, self._on_wrench, queue_size=1000)
        rospy.Timer(rospy.Duration(1.0), lambda _e: self.updater.update())
        rospy.loginfo(f"safety_monitor: envelope {config}")

    def _after(self):
        """Publish the entries decided since the last call; refresh the parameters on a change."""
        m = self.monitor
        decided = m.take_decided()
        for v in decided:
            prefix = "external " if v.external else ""
            self.pub_events.publish(String(f"{prefix}{v.kind} at t={v.t:.3f} s: {v.text}"))
            if not v.external:
                rospy.logwarn_throttle(1.0, f"safety_monitor: {v.kind}: {v.text}")
        if decided or (m.total, m.external_total) != (self.reported_total, self.reported_external):
            self._report()

    def _report(self):
        m = self.monitor
        self.reported_total = m.total
        self.reported_external = m.external_total
        rospy.set_param("~violations", m.total)
        rospy.set_param("~violations_by_kind", dict(m.counts))
        rospy.set_param("~worst", {k: round(float(v), 4) for k, v in m.worst.items()})
        # when each violation began (the last max_events): lets an evaluation tell violations
        # during a scripted push from the controllers' own
        rospy.set_param("~events", [[round(float(v.t), 3), v.kind] for v in m.events])
        rospy.set_param("~external", m.external_total)
        rospy.set_param("~external_by_kind", dict(m.external))
        rospy.set_param(
            "~external_events", [[round(float(v.t), 3), v.kind] for v in m.external_events]
        )

    def _on_command(self, msg):
        with self.lock:
            self.monitor.on_command(rospy.get_time(), msg.velocities)
            self._after()

    def _on_joints(self, msg):
        t = msg.header.stamp.to_sec() if not msg.header.stamp.is_zero() else rospy.get_time()
        with self.lock:
            self.monitor.on_joint_positions(t, list(msg.name), list(msg.position))
            self._after()

    def _on_pose(self, msg):
        t = msg.header.stamp.to_sec() if not msg.header.stamp.is_zero() else rospy.get_time()
        p = msg.pose.position
        with self.lock:
            self.monitor.on_tool_position(t, [p.x, p.y, p.z])
            self._after()

    def _on_wrench(self, msg):
        t = msg.header.stamp.to_sec() if not msg.header.stamp.is_zero() else rospy.get_time()
        f = msg.wrench.force
        with self.lock:
            self.monitor.on_wrench(t, [f.x, f.y, f.z])
            self._after()

    def _diagnose(self, stat):
        with self.lock:
            m = self.monitor
            level = DiagnosticStatus.ERROR if m.total else DiagnosticStatus.OK
            stat.summary(level, f"{m.total} violations" if m.total else "inside the envelope")
            stat.add("external entries (a force on the hand moved the arm)", str(m.external_total))
            worst = m.worst  # derived (envelope.py): once per update
            for k in KINDS:
                stat.add(f"{k} violations", str(m.counts[k]))
                stat.add(f"{k} worst", f"{worst[k]:.4f}")
                stat.add(f"{k} peak", f"{m.peak[k]:.4f}")
            for k, n in m.rejected.items():
                stat.add(f"{k} rejected (total)", str(n))
            rospy.set_param("~worst", {k: round(float(v), 4) for k, v in worst.items()})
        rospy.set_param(
            "~peak", {k: round(float(v), 4) for k, v in m.peak.items() if math.isfinite(v)}
        )
        return stat


def main(argv=None):
    rospy.init_node("safety_monitor", argv=argv if argv is not None else sys.argv)
    try:
        SafetyMonitorNode()
    except ConfigError as exc:
        rospy.logfatal(f"safety_monitor: {exc}")
        raise SystemExit(1) from None
    rospy.spin()
