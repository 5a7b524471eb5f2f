<launch>
  <!-- The embedded default: the simulated WAM world plus the package's nodes, headless.
       roslaunch online_behavior_selection sim.launch task:=drawer_opening method:=reactive
         scenario:=drawer_strong seed:=3  (scenario: a name in config/scenarios/ or a path) -->
  <arg name="task" default="drawer_opening" doc="drawer_opening | ball_grasping"/>
  <arg name="method" default="reactive" doc="reactive | linear"/>
  <arg name="scenario" default="none" doc="name in config/scenarios/ (none, drawer_light, balls_strong...) or an absolute path"/>
  <arg name="seed" default="0"/>
  <arg name="realtime" default="false" doc="false: lockstep (tests, evaluation); true: wall clock"/>
  <arg name="rviz" default="false"/>
  <arg name="record" default="" doc="bag file to record to ('' = none)"/>
  <arg name="vision_model" default=""/>
  <arg name="lockstep" value="$(eval not realtime)"/>

  <param name="/use_sim_time" value="true"/>
  <!-- the supervisor reads the stamped copy of the FT stream (exact sample times in lockstep) -->
  <param name="/wam_sim/publish_wrench_stamped" value="true"/>

  <include file="$(find online_behavior_selection)/launch/world.launch">
    <arg name="task" value="$(eval {'drawer_opening': 'drawer', 'ball_grasping': 'balls'}[task])"/>
    <arg name="scenario" value="$(arg scenario)"/>
    <arg name="lockstep_nodes" value="$(eval '[/supervisor, /controller]' if lockstep else '[]')"/>
    <arg name="seed" value="$(arg seed)"/>
    <arg name="realtime" value="$(arg realtime)"/>
    <arg name="record" value="$(arg record)"/>
  </include>

  <include file="$(find online_behavior_selection)/launch/supervisor.launch">
    <arg name="task" value="$(arg task)"/>
    <arg name="method" value="$(arg method)"/>
    <arg name="vision_model" value="$(arg vision_model)"/>
    <arg name="lockstep" value="$(arg lockstep)"/>
    <!-- the simulator stamps its FT samples on this topic; the unstamped /fts/fts_states of
         wam_node carries the same data -->
    <arg name="wrench_topic" value="/fts/wrench_stamped"/>
    <arg name="wrench_type" value="stamped"/>
  </include>

  <include file="$(find online_behavior_selection)/launch/controller.launch">
    <arg name="views_dir" value="$(find online_behavior_selection)/config/views/$(arg task)"/>
    <arg name="lockstep" value="$(arg lockstep)"/>
    <arg name="load_robot_description" value="false"/>  <!-- world.launch loads it -->
  </include>

  <!-- The ball detector feeds the controller's ball servo. It is not a lockstep node: it acks
       per camera frame only, and the simulator waits for acks at every 2 ms step. -->
  <include if="$(eval task == 'ball_grasping')" file="$(find online_behavior_selection)/launch/vision.launch"/>

  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz"
        args="-d $(find online_behavior_selection)/config/rviz/inspect.rviz"/>
</launch>
