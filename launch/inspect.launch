<launch>
  <!-- rviz view of the belief, the controllers and the robot: against the simulator (default),
       a live robot (source:=live) or a bag (bag:=/path/file.bag, played with its clock). -->
  <arg name="bag" default=""/>
  <arg name="source" default="$(eval 'bag' if bag else 'sim')" doc="sim | live | bag"/>
  <arg name="task" default="drawer_opening"/>
  <arg name="rviz" default="true"/>

  <param name="robot_description" textfile="$(find online_behavior_selection)/urdf/wam7_softhand.urdf"/>

  <group if="$(eval source == 'sim')">
    <include file="$(find online_behavior_selection)/launch/sim.launch">
      <arg name="task" value="$(arg task)"/>
      <arg name="realtime" value="true"/>
    </include>
  </group>

  <group if="$(eval source == 'bag')">
    <param name="/use_sim_time" value="true"/>
    <node pkg="rosbag" type="play" name="bag_player" args="--clock $(arg bag)" required="true"/>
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
  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz"
        args="-d $(find online_behavior_selection)/config/rviz/inspect.rviz"/>
</launch>
