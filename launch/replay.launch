<launch>
  <!-- The supervisor on a recorded bag, no simulator: the bag's clock is the time base and its
       JPEG colour stream is decompressed for the supervisor (Debian's image_transport has no
       compressed plugin; image_decompressor reads the same CompressedImage format).
       Used by inspect.launch (source:=bag) and the bag rostests; the bag itself is played by
       the caller (rosbag play with its clock option). doc/inspection.md. -->
  <arg name="task" default="drawer_opening"/>
  <arg name="method" default="reactive"/>
  <!-- the simulator's bags carry the stamped FT stream; a real WAM's carry /fts/fts_states -->
  <arg name="wrench_topic" default="/fts/wrench_stamped"/>
  <arg name="wrench_type" default="stamped"/>

  <param name="/use_sim_time" value="true"/>
  <include file="$(find online_behavior_selection)/launch/supervisor.launch">
    <arg name="task" value="$(arg task)"/>
    <arg name="overrides" value="$(find online_behavior_selection)/config/tasks/$(arg task)_supervisor.yaml"/>
    <arg name="method" value="$(arg method)"/>
    <arg name="wrench_topic" value="$(arg wrench_topic)"/>
    <arg name="wrench_type" value="$(arg wrench_type)"/>
  </include>
  <node pkg="online_behavior_selection" type="image_decompressor" name="colour_decompressor">
    <remap from="image" to="/camera/color/image_raw"/>
    <remap from="image/compressed" to="/camera/color/image_raw/compressed"/>
  </node>
</launch>
