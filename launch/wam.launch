<launch>
  <!-- The package's graph on a real Barrett WAM, against a running classic wam_node
       (/wam/joint_states, /wam/pose, /fts/fts_states, /wam/jnt_vel_cmd), a RealSense wrist
       camera (/camera/color/*, /camera/aligned_depth_to_color/*) and the soft hand's
       inflation driver (/hand/inflation). Nothing here starts a simulator; wall clock, no
       lockstep. Start wam_node first, then
         roslaunch online_behavior_selection wam.launch task:=drawer_opening method:=reactive \
             views_dir:=/your/goal/views vision_model:=/your/model.joblib
       The shipped goal views and vision models were recorded in the simulator: on a real
       cabinet record your own (record_views goal-view; record_views live and
       train_vision for the SVM: doc/vision.md). rviz on top:
         roslaunch online_behavior_selection inspect.launch source:=live task:=...
       (it starts robot_state_publisher; the nodes here need no TF). -->
  <arg name="task" default="drawer_opening" doc="drawer_opening | ball_grasping"/>
  <arg name="method" default="reactive" doc="reactive | linear"/>
  <arg name="wrench_topic" default="/fts/fts_states" doc="the FT stream of your setup"/>
  <arg name="wrench_type" default="wrench" doc="wrench (wam_node, unstamped) | stamped"/>
  <arg name="vision_model" default="" doc="'' = the model the task file names"/>
  <arg name="views_dir" default="$(find online_behavior_selection)/config/views/$(arg task)"/>
  <arg name="manager" default="" doc="nodelet manager to load the controller into; '' = its own node"/>
  <arg name="backend" default="wam_driver" doc="wam_driver (wam_msgs/RTJointVel) | ros_control"/>
  <arg name="safety" default="$(find online_behavior_selection)/config/safety.yaml"/>
  <arg name="driver_config" default="" doc="controller parameters for the driver's loop: config/velocity_loop_controller.yaml keeps a joint reference on wam_node's velocity loop"/>

  <param name="robot_description" textfile="$(find online_behavior_selection)/urdf/wam7_softhand.urdf"/>

  <include file="$(find online_behavior_selection)/launch/graph.launch">
    <arg name="task" value="$(arg task)"/>
    <arg name="method" value="$(arg method)"/>
    <arg name="wrench_topic" value="$(arg wrench_topic)"/>
    <arg name="wrench_type" value="$(arg wrench_type)"/>
    <arg name="vision_model" value="$(arg vision_model)"/>
    <arg name="views_dir" value="$(arg views_dir)"/>
    <arg name="manager" value="$(arg manager)"/>
    <arg name="backend" value="$(arg backend)"/>
    <arg name="safety" value="$(arg safety)"/>
    <arg name="driver_config" value="$(arg driver_config)"/>
  </include>
</launch>
