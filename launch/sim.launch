<launch>
  <!-- The embedded default: the simulated WAM world plus the package's nodes, headless.
       roslaunch online_behavior_selection sim.launch task:=drawer_opening method:=reactive
         scenario:=$(find online_behavior_selection)/config/scenarios/drawer_opening_strong.yaml -->
  <arg name="task" default="drawer_opening" doc="drawer_opening | ball_grasping"/>
  <arg name="method" default="reactive" doc="reactive | linear"/>
  <arg name="scenario" default="$(find online_behavior_selection)/config/scenarios/$(arg task)_none.yaml"/>
  <arg name="seed" default="0"/>
  <arg name="realtime" default="false" doc="false: lockstep (tests, evaluation); true: wall clock"/>
  <arg name="rviz" default="false"/>
  <arg name="record" default="" doc="bag file to record to ('' = none)"/>
  <arg name="vision_model" default=""/>
  <arg name="lockstep" value="$(eval not realtime)"/>

  <param name="/use_sim_time" value="true"/>

  <include file="$(find online_behavior_selection)/launch/world.launch">
    <arg name="task" value="$(arg task)"/>
    <arg name="scenario" value="$(arg scenario)"/>
    <arg name="seed" value="$(arg seed)"/>
    <arg name="realtime" value="$(arg realtime)"/>
    <arg name="record" value="$(arg record)"/>
  </include>

  <include file="$(find online_behavior_selection)/launch/supervisor.launch">
    <arg name="task" value="$(arg task)"/>
    <arg name="method" value="$(arg method)"/>
    <arg name="vision_model" value="$(arg vision_model)"/>
    <arg name="lockstep" value="$(arg lockstep)"/>
  </include>

  <include file="$(find online_behavior_selection)/launch/controller.launch">
    <arg name="views_dir" value="$(find online_behavior_selection)/config/views/$(arg task)"/>
    <arg name="lockstep" value="$(arg lockstep)"/>
    <arg name="load_robot_description" value="false"/>  <!-- world.launch loads it -->
  </include>

  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz"
        args="-d $(find online_behavior_selection)/config/rviz/inspect.rviz"/>
</launch>
