"""world_markers: the simulator's drawer, cabinet and balls as a MarkerArray for rviz.

Subscribes /sim/ground_truth/{drawer_pose,drawer_opening,ball_poses} (live or from a bag) and
publishes ~markers in their frame (`world`). A display only: the controllers never see it.
Private parameter: world_file (default: the shipped config/sim/world.yaml).
"""

from __future__ import annotations

import sys

import numpy as np
import rospy
from geometry_msgs.msg import Point, Pose, PoseArray, PoseStamped, Quaternion, Vector3
from std_msgs.msg import ColorRGBA, Float64
from visualization_msgs.msg import Marker, MarkerArray

from ..common.config_check import ConfigError
from ..common.geometry import quaternion_to_matrix
from ..common.world_description import DEFAULT_WORLD_FILE, load_world_params
from .world_markers import cabinet_boxes, cabinet_position, drawer_boxes


class WorldMarkersNode:
    def __init__(self):
        path = rospy.get_param("~world_file", str(DEFAULT_WORLD_FILE))
        try:
            p = load_world_params(path)
        except (ConfigError, OSError) as exc:
            rospy.logfatal(f"{rospy.get_name()}/world_file: {exc}")
            sys.exit(1)
        self.drawer = drawer_boxes(
            p.drawer.handle_radius, p.drawer.handle_length, p.drawer.handle_proud
        )
        self.cab = p.cabinet
        self.ball_radius, self.ball_rgba = p.balls.radius, ColorRGBA(*p.balls.rgba)
        self.opening = 0.0
        self.balls = None
        self.pub = rospy.Publisher("~markers", MarkerArray, queue_size=2)
        rospy.Subscriber("/sim/ground_truth/drawer_opening", Float64, self._on_opening)
        rospy.Subscriber("/sim/ground_truth/ball_poses", PoseArray, self._on_balls, queue_size=1)
        rospy.Subscriber("/sim/ground_truth/drawer_pose", PoseStamped, self._on, queue_size=1)
        self._last = None

    def _on_opening(self, msg):
        self.opening = msg.data

    def _on_balls(self, msg):
        self.balls = msg

    def _on(self, msg: PoseStamped):
        stamp = msg.header.stamp
        if self._last is not None and stamp >= self._last and (stamp - self._last).to_sec() < 0.1:
            return  # 10 Hz is plenty for furniture
        self._last = stamp
        q = msg.pose.orientation
        try:
            R = quaternion_to_matrix(q.x, q.y, q.z, q.w)
        except ValueError as exc:  # a zero quaternion has no orientation to draw
            rospy.logwarn_throttle(5.0, f"{rospy.get_name()}: drawer pose: {exc}")
            return
        p = np.array([msg.pose.position.x, msg.pose.position.y, msg.pose.position.z])
        cab_origin = cabinet_position(p, R[:, 0], self.opening)
        plinth = cab_origin[2]  # the cabinet's foot stands on a plinth down to the floor, z = 0
        arr, c = MarkerArray(), self.cab
        frame = msg.header.frame_id or "world"
        for ns, origin, boxes in (
            ("drawer", p, self.drawer),
            ("cabinet", cab_origin, cabinet_boxes(c.depth, c.width, c.height, plinth)),
        ):
            for i, box in enumerate(boxes):
                m = Marker(type=Marker.CUBE, action=Marker.ADD, ns=ns, id=i)
                m.header.frame_id, m.header.stamp = frame, stamp
                centre = origin + R @ np.asarray(box.centre)
                m.pose = Pose(Point(*centre), msg.pose.orientation)
                m.scale = Vector3(*box.size)
                m.color = ColorRGBA(*box.rgba)
                arr.markers.append(m)
        if self.balls is not None:
            for i, b in enumerate(self.balls.poses):
                m = Marker(type=Marker.SPHERE, action=Marker.ADD, ns="balls", id=i)
                m.header.frame_id, m.header.stamp = self.balls.header.frame_id or frame, stamp
                m.pose = Pose(b.position, Quaternion(0, 0, 0, 1))
                m.scale = Vector3(*(3 * [2 * self.ball_radius]))
                m.color = self.ball_rgba
                arr.markers.append(m)
        self.pub.publish(arr)


def main():
    rospy.init_node("world_markers")
    WorldMarkersNode()
    rospy.spin()
