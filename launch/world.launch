<launch>
  <!-- The simulated world: wam_sim + robot_state_publisher (+ fault_injector for a scenario's
       process faults). Headless; lockstep by default (set use_sim_time, the simulator
       publishes /clock). See doc/simulation.md. -->
  <arg name="task" default="drawer"/>            <!-- drawer | balls -->
  <arg name="scenario" default="none"/>          <!-- name in config/scenarios/ or an absolute path -->
  <arg name="seed" default="0"/>
  <arg name="realtime" default="false"/>
  <arg name="camera_rate" default="30.0"/>
  <arg name="lockstep_nodes" default="[]"/>      <!-- YAML list of node names that ack -->
  <arg name="duration" default="0.0"/>           <!-- s of sim time, 0: until shutdown -->
  <arg name="record" default=""/>                <!-- bag file to record to, empty: none -->
  <arg name="world" default="$(find online_behavior_selection)/config/sim/world.yaml"/>  <!-- world parameter file -->
  <arg name="clock_period" default="0.002"/>     <!-- s of sim time between /clock messages -->
  <arg name="state_publisher" default="true"/>   <!-- robot_state_publisher (TF of the arm, for rviz) -->
  <arg name="fault_injector" default="false"/>   <!-- the fault_injector node: needed by a scenario with kill_node / unload_nodelet -->

  <param name="/use_sim_time" value="true"/>
  <param name="robot_description" textfile="$(find online_behavior_selection)/urdf/wam7_softhand.urdf"/>

  <arg name="scenario_path" value="$(eval scenario if scenario.startswith('/') else find('online_behavior_selection') + '/config/scenarios/' + scenario + '.yaml')"/>

  <node pkg="online_behavior_selection" type="wam_sim" name="wam_sim" output="screen" required="true">
    <param name="task" value="$(arg task)"/>
    <param name="scenario" value="$(arg scenario_path)"/>
    <param name="seed" value="$(arg seed)"/>
    <param name="realtime" value="$(arg realtime)"/>
    <param name="camera_rate" value="$(arg camera_rate)"/>
    <param name="duration" value="$(arg duration)"/>
    <param name="world_file" value="$(arg world)"/>
    <param name="clock_period" value="$(arg clock_period)"/>
    <rosparam param="lockstep_nodes" subst_value="true">$(arg lockstep_nodes)</rosparam>
  </node>

  <!-- carries out the scenario's process faults when wam_sim fires them (doc/nodes/fault_injector.md) -->
  <node if="$(arg fault_injector)" pkg="online_behavior_selection" type="fault_injector" name="fault_injector" output="screen"/>

  <node if="$(arg state_publisher)" pkg="robot_state_publisher" type="robot_state_publisher" name="robot_state_publisher">
    <remap from="joint_states" to="/wam/joint_states"/>
  </node>

  <node if="$(eval record != '')" pkg="rosbag" type="record" name="record"
        args="-O $(arg record) /wam/joint_states /wam/pose /fts/fts_states /fts/wrench_stamped /hand/inflation /wam/jnt_vel_cmd /camera/color/image_raw /camera/color/camera_info /camera/aligned_depth_to_color/image_raw /camera/aligned_depth_to_color/camera_info /sim/ground_truth/drawer_opening /sim/ground_truth/ball_poses /sim/ground_truth/balls_removed /sim/ground_truth/phase /supervisor/belief /supervisor/command /supervisor/wrench /controller/state /ball_detector/balls /tf /tf_static /clock"/>
</launch>
