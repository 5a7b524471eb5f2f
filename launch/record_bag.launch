<launch>
  <!-- The simulated graph of sim.launch (lockstep) plus a JPEG compressor for the colour
       camera, for recording test bags (tools/record_test_bags.sh; doc/inspection.md). The
       recorder itself (rosbag record) is started by online_behavior_selection.inspection.record_bag. -->
  <arg name="task" default="drawer_opening"/>
  <arg name="method" default="reactive"/>
  <arg name="scenario" default="none"/>
  <arg name="seed" default="0"/>
  <arg name="image_rate" default="4.0" doc="Hz of recorded colour frames"/>
  <arg name="jpeg_quality" default="75"/>

  <include file="$(find online_behavior_selection)/launch/sim.launch">
    <arg name="task" value="$(arg task)"/>
    <arg name="method" value="$(arg method)"/>
    <arg name="scenario" value="$(arg scenario)"/>
    <arg name="seed" value="$(arg seed)"/>
  </include>

  <node pkg="online_behavior_selection" type="image_compressor" name="colour_compressor">
    <remap from="image" to="/camera/color/image_raw"/>
    <remap from="image/compressed" to="/camera/color/image_raw/compressed"/>
    <param name="max_rate" value="$(arg image_rate)"/>
    <param name="jpeg_quality" value="$(arg jpeg_quality)"/>
  </node>
</launch>
