<launch>
  <!-- The package's own nodes, the same on the real WAM (wam.launch) and in the simulator
       (sim.launch): the supervisor, the controller (node, or nodelet with manager:=), the
       safety monitor and, for grasping, the ball detector. It starts no robot, no world and
       no robot_description; the including file does. -->
  <arg name="task" default="drawer_opening" doc="drawer_opening | ball_grasping"/>
  <arg name="method" default="reactive" doc="reactive | linear"/>
  <arg name="wrench_topic" default="/fts/fts_states" doc="the FT stream"/>
  <arg name="wrench_type" default="wrench" doc="wrench (wam_node, unstamped) | stamped"/>
  <arg name="vision_model" default="" doc="'' = the model the task file names"/>
  <arg name="views_dir" default="$(find online_behavior_selection)/config/views/$(arg task)"/>
  <arg name="manager" default="" doc="nodelet manager to load the controller into; '' = its own node"/>
  <arg name="backend" default="wam_driver" doc="wam_driver (wam_msgs/RTJointVel) | ros_control"/>
  <arg name="safety" default="$(find online_behavior_selection)/config/safety.yaml"/>
  <arg name="lockstep" default="false" doc="simulator only: step with the simulated world"/>
  <arg name="respawn" default="false" doc="true: supervisor and nodelet loader restart when they die (fault episodes)"/>
  <arg name="driver_config" default="" doc="controller parameters for the driver's loop (controller.launch), e.g. config/velocity_loop_controller.yaml"/>

  <include file="$(find online_behavior_selection)/launch/supervisor.launch">
    <arg name="task" value="$(arg task)"/>
    <arg name="overrides" value="$(find online_behavior_selection)/config/tasks/$(arg task)_supervisor.yaml"/>
    <arg name="method" value="$(arg method)"/>
    <arg name="wrench_topic" value="$(arg wrench_topic)"/>
    <arg name="wrench_type" value="$(arg wrench_type)"/>
    <arg name="vision_model" value="$(arg vision_model)"/>
    <arg name="lockstep" value="$(arg lockstep)"/>
    <arg name="respawn" value="$(arg respawn)"/>
  </include>

  <include file="$(find online_behavior_selection)/launch/controller.launch">
    <arg name="views_dir" value="$(arg views_dir)"/>
    <arg name="overrides" value="$(find online_behavior_selection)/config/tasks/$(arg task)_controller.yaml"/>
    <arg name="manager" value="$(arg manager)"/>
    <arg name="backend" value="$(arg backend)"/>
    <arg name="lockstep" value="$(arg lockstep)"/>
    <arg name="respawn" value="$(arg respawn)"/>
    <arg name="load_robot_description" value="false"/>  <!-- the including file loads it -->
    <arg name="driver_config" value="$(arg driver_config)"/>
  </include>

  <!-- Records every envelope violation (config/safety.yaml); the controller enforces its own,
       a little inside. -->
  <node pkg="online_behavior_selection" type="safety_monitor" name="safety_monitor" output="screen">
    <param name="config" value="$(arg safety)"/>
    <remap from="wrench" to="/supervisor/wrench"/>
  </node>

  <!-- The ball detector feeds the controller's ball servo; in lockstep a frame node (acks each
       frame on /lockstep/frame_ack), not a per-step lockstep node. -->
  <include if="$(eval task == 'ball_grasping')" file="$(find online_behavior_selection)/launch/vision.launch">
    <arg name="lockstep" value="$(arg lockstep)"/>
  </include>
</launch>
