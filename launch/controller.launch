<launch>
  <!-- The controller: standalone node (manager:="") or the same nodelet in a manager. -->
  <arg name="manager" default="" doc="nodelet manager to load into; empty = standalone node"/>
  <arg name="views_dir" default="" doc="IBVS goal views directory"/>
  <arg name="rate" default="500" doc="command rate (Hz)"/>
  <arg name="lockstep" default="false" doc="one tick per joint state and /lockstep/ack; every colour frame acked on /lockstep/frame_ack (sim)"/>
  <arg name="backend" default="wam_driver" doc="wam_driver | ros_control"/>
  <arg name="load_robot_description" default="true"/>
  <arg name="respawn" default="false" doc="nodelet only: the loader respawns (reloads it) when it exits"/>
  <arg name="config" default="$(find online_behavior_selection)/config/controller.yaml"/>
  <arg name="overrides" default="" doc="optional parameter file loaded over config, e.g. config/tasks/ball_grasping_controller.yaml"/>
  <arg name="driver_config" default="" doc="optional parameter file for the driver's loop, loaded last: config/velocity_loop_controller.yaml for a WAM on wam_node or the simulator's velocity_loop servo"/>

  <param if="$(arg load_robot_description)" name="robot_description"
         textfile="$(find online_behavior_selection)/urdf/wam7_softhand.urdf"/>

  <remap from="joint_states" to="/wam/joint_states"/>
  <remap from="wrench" to="/supervisor/wrench"/>
  <remap from="command" to="/supervisor/command"/>
  <remap from="balls" to="/ball_detector/balls"/>
  <remap from="camera_info" to="/camera/color/camera_info"/>
  <remap from="color_image" to="/camera/color/image_raw"/>
  <remap from="depth_image" to="/camera/aligned_depth_to_color/image_raw"/>
  <remap from="jnt_vel_cmd" to="/wam/jnt_vel_cmd"/>
  <remap from="hand_inflation" to="/hand/inflation"/>
  <remap from="lockstep_ack" to="/lockstep/ack"/>
  <remap from="lockstep_frame_ack" to="/lockstep/frame_ack"/>

  <node if="$(eval manager == '')" pkg="online_behavior_selection" type="controller_node"
        name="controller" output="screen" required="true">
    <rosparam command="load" file="$(arg config)"/>
    <rosparam if="$(eval overrides != '')" command="load" file="$(arg overrides)"/>
    <rosparam if="$(eval driver_config != '')" command="load" file="$(arg driver_config)"/>
    <param name="views_dir" value="$(arg views_dir)"/>
    <param name="rate" value="$(arg rate)"/>
    <param name="lockstep" value="$(arg lockstep)"/>
    <param name="backend" value="$(arg backend)"/>
  </node>
  <node unless="$(eval manager == '')" pkg="nodelet" type="nodelet" name="controller"
        args="load online_behavior_selection/ControllerNodelet $(arg manager)" output="screen"
        respawn="$(arg respawn)">
    <rosparam command="load" file="$(arg config)"/>
    <rosparam if="$(eval overrides != '')" command="load" file="$(arg overrides)"/>
    <rosparam if="$(eval driver_config != '')" command="load" file="$(arg driver_config)"/>
    <param name="views_dir" value="$(arg views_dir)"/>
    <param name="rate" value="$(arg rate)"/>
    <param name="lockstep" value="$(arg lockstep)"/>
    <param name="backend" value="$(arg backend)"/>
  </node>
</launch>
