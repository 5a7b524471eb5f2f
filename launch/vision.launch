<launch>
  <!-- Tennis-ball detector (doc/vision.md): colour + aligned depth + camera_info of the wrist
       camera -> /ball_detector/balls. The histogram comes from `record_views histogram`. -->
  <arg name="histogram_file" default="$(find online_behavior_selection)/config/vision/ball_histogram.npz"/>
  <arg name="config" default="$(find online_behavior_selection)/config/vision/ball_detector.yaml"/>
  <arg name="use_depth" default="true"/>
  <arg name="lockstep" default="false"/>
  <node pkg="online_behavior_selection" type="ball_detector" name="ball_detector" output="screen" required="true">
    <rosparam command="load" file="$(arg config)"/>
    <param name="histogram_file" value="$(arg histogram_file)"/>
    <param name="use_depth" value="$(arg use_depth)"/>
    <param name="lockstep" value="$(arg lockstep)"/>
  </node>
</launch>
