<launch>
  <!-- rviz view of the belief, the controllers and the robot (doc/inspection.md):
         roslaunch online_behavior_selection inspect.launch                    # simulator, paced
         roslaunch online_behavior_selection inspect.launch source:=live       # a running WAM graph
         roslaunch online_behavior_selection inspect.launch bag:=/abs/file.bag # replay through the supervisor
       With a bag, the supervisor runs on the bag's sensor topics (its clock, no simulator) and
       its belief is what you see; the bag's recorded ball detections are drawn on the camera. -->
  <arg name="bag" default=""/>
  <arg name="source" default="$(eval 'bag' if bag else 'sim')" doc="sim | live | bag"/>
  <arg name="task" default="drawer_opening" doc="drawer_opening | ball_grasping"/>
  <arg name="method" default="reactive"/>
  <arg name="scenario" default="none"/>
  <arg name="rate" default="1.0" doc="bag play rate"/>
  <arg name="loop" default="false" doc="play the bag again and again"/>
  <arg name="rviz" default="true"/>
  <arg name="loop_flag" value="$(eval '-l' if loop else '')"/>

  <param name="robot_description" textfile="$(find online_behavior_selection)/urdf/wam7_softhand.urdf"/>

  <group if="$(eval source == 'sim')">
    <include file="$(find online_behavior_selection)/launch/sim.launch">
      <arg name="task" value="$(arg task)"/>
      <arg name="method" value="$(arg method)"/>
      <arg name="scenario" value="$(arg scenario)"/>
      <arg name="realtime" value="true"/>
    </include>
  </group>

  <group if="$(eval source == 'bag')">
    <include file="$(find online_behavior_selection)/launch/replay.launch">
      <arg name="task" value="$(arg task)"/>
      <arg name="method" value="$(arg method)"/>
    </include>
    <!-- -d: let the supervisor load its vision model and subscribe before the first sample -->
    <node pkg="rosbag" type="play" name="bag_player"
          args="--clock -d 5 -r $(arg rate) $(arg loop_flag) $(arg bag)"/>
    <node pkg="robot_state_publisher" type="robot_state_publisher" name="robot_state_publisher">
      <remap from="joint_states" to="/wam/joint_states"/>
    </node>
  </group>

  <group if="$(eval source == 'live')">
    <node pkg="robot_state_publisher" type="robot_state_publisher" name="robot_state_publisher">
      <remap from="joint_states" to="/wam/joint_states"/>
    </node>
  </group>

  <node pkg="online_behavior_selection" type="belief_markers" name="belief_markers">
    <remap from="belief" to="/supervisor/belief"/>
  </node>
  <!-- the furniture from the simulator's ground truth (a display only; absent on a real robot) -->
  <node unless="$(eval source == 'live')" pkg="online_behavior_selection" type="world_markers"
        name="world_markers"/>
  <node pkg="online_behavior_selection" type="camera_overlay" name="camera_overlay">
    <remap from="image" to="/camera/color/image_raw"/>
  </node>
  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz"
        args="-d $(find online_behavior_selection)/config/rviz/inspect.rviz"/>
</launch>
