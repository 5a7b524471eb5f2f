"""belief_markers: Belief -> MarkerArray (bars, labels, MAP state and active controller)."""

from __future__ import annotations

import rospy
from geometry_msgs.msg import Point
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from online_behavior_selection.msg import Belief

from .belief_markers import layout_bars, title_text

WIDTH = 0.08
# Saturated hues that nothing else in the view has (the hand is orange, the balls yellow-green,
# the arm grey, the furniture brown): the screenshot test finds the bars by them.
BAR_RGBA = (0.2, 0.5, 0.9, 1.0)  # blue
MAP_RGBA = (0.1, 0.8, 0.35, 1.0)  # green: the MAP state's bar


class BeliefMarkersNode:
    def __init__(self):
        self.frame = rospy.get_param("~frame_id", "wam/base_link")
        origin = rospy.get_param("~origin", [0.0, -0.6, 0.0])
        if not isinstance(origin, list) or len(origin) != 3:
            rospy.logfatal(
                f"{rospy.get_name()}/origin: must be a list of 3 numbers (got {origin!r})"
            )
            raise SystemExit(1)
        self.origin = [float(v) for v in origin]
        self.pub = rospy.Publisher("~markers", MarkerArray, queue_size=2)
        rospy.Subscriber("belief", Belief, self._on_belief, queue_size=1)
        self._last = rospy.Time(0)

    def _on_belief(self, b: Belief):
        # rviz needs no more than ~20 Hz; the belief comes at the FT rate
        if (b.header.stamp - self._last).to_sec() < 0.05 and b.header.stamp >= self._last:
            return
        self._last = b.header.stamp
        arr = MarkerArray()
        ox, oy, oz = self.origin
        for i, bar in enumerate(layout_bars(b.states, b.probabilities, b.map_state, WIDTH)):
            m = Marker(type=Marker.CUBE, action=Marker.ADD, ns="belief_bars", id=i)
            m.header.frame_id, m.header.stamp = self.frame, b.header.stamp
            m.pose.position = Point(ox, oy + bar.x, oz + bar.height / 2)
            m.pose.orientation.w = 1.0
            m.scale.x, m.scale.y, m.scale.z = WIDTH, WIDTH, bar.height
            m.color = ColorRGBA(*(MAP_RGBA if bar.highlighted else BAR_RGBA))
            arr.markers.append(m)
            t = Marker(type=Marker.TEXT_VIEW_FACING, action=Marker.ADD, ns="belief_labels", id=i)
            t.header = m.header
            t.pose.position = Point(ox, oy + bar.x, oz - 0.05)
            t.pose.orientation.w = 1.0
            t.scale.z = 0.03
            t.color = ColorRGBA(1, 1, 1, 1)
            t.text = f"{bar.label}\n{bar.probability:.2f}"
            arr.markers.append(t)
        title = Marker(type=Marker.TEXT_VIEW_FACING, action=Marker.ADD, ns="belief_title", id=0)
        title.header.frame_id, title.header.stamp = self.frame, b.header.stamp
        title.pose.position = Point(ox, oy, oz + 0.62)
        title.pose.orientation.w = 1.0
        title.scale.z = 0.045
        title.color = ColorRGBA(1, 1, 0.3, 1)
        title.text = title_text(b)
        arr.markers.append(title)
        self.pub.publish(arr)


def main():
    rospy.init_node("belief_markers")
    BeliefMarkersNode()
    rospy.spin()
