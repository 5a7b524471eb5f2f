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
  <arg name="world" default="$(find online_behavior_selection)/config/sim/world.yaml" doc="the simulator's world parameter file"/>
  <arg name="vision_model" default=""/>
  <arg name="restartable" default="false" doc="true: the supervisor respawns, the controller is a nodelet in /nodelet_manager whose loader respawns, and the fault_injector runs (process-fault scenarios)"/>
  <arg name="safety" default="$(find online_behavior_selection)/config/safety.yaml"/>
  <arg name="frame_acks" default="true" doc="lockstep: wait for every frame consumer per camera frame (false: faster, outcomes depend on load)"/>
  <arg name="driver_config" default="" doc="controller parameters for the driver's loop: config/velocity_loop_controller.yaml with a world whose robot.stream_servo is velocity_loop"/>
  <arg name="state_publisher" default="true" doc="robot_state_publisher: TF of the arm for rviz and bags (headless evaluation episodes turn it off)"/>
  <arg name="lockstep" value="$(eval not realtime)"/>

  <param name="/use_sim_time" value="true"/>
  <!-- the supervisor reads the stamped copy of the FT stream (exact sample times in lockstep) -->
  <param name="/wam_sim/publish_wrench_stamped" value="true"/>
  <!-- Lockstep frame nodes (doc/interfaces.md): every consumer of camera frames that steers the
       robot (supervisor vision, controller IBVS, ball detector) acks each frame, and the
       simulator steps on only when all have processed it. The supervisor must have a vision
       model (both shipped tasks do): one without it never says ready, costing the 30 s
       start-up timeout. -->
  <rosparam if="$(eval lockstep and frame_acks)" param="/wam_sim/lockstep_frame_nodes" subst_value="true">$(eval '[/supervisor, /controller, /ball_detector]' if task == 'ball_grasping' else '[/supervisor, /controller]')</rosparam>

  <include file="$(find online_behavior_selection)/launch/world.launch">
    <arg name="task" value="$(eval {'drawer_opening': 'drawer', 'ball_grasping': 'balls'}[task])"/>
    <arg name="scenario" value="$(arg scenario)"/>
    <arg name="lockstep_nodes" value="$(eval '[/supervisor, /controller]' if lockstep else '[]')"/>
    <arg name="seed" value="$(arg seed)"/>
    <arg name="realtime" value="$(arg realtime)"/>
    <arg name="record" value="$(arg record)"/>
    <arg name="world" value="$(arg world)"/>
    <!-- lockstep nodes act on sample stamps; /clock every 10 ms is enough for timers and
         receipt times (doc/interfaces.md, Lockstep) -->
    <arg name="clock_period" value="$(eval 0.01 if lockstep else 0.002)"/>
    <arg name="state_publisher" value="$(eval state_publisher or rviz)"/>
    <!-- process faults (kill_node, unload_nodelet) need a graph that restarts what they end -->
    <arg name="fault_injector" value="$(arg restartable)"/>
  </include>

  <!-- the package's nodes, as on the real WAM (wam.launch) -->
  <include file="$(find online_behavior_selection)/launch/graph.launch">
    <arg name="task" value="$(arg task)"/>
    <arg name="method" value="$(arg method)"/>
    <arg name="vision_model" value="$(arg vision_model)"/>
    <!-- the simulator stamps its FT samples on this topic; the unstamped /fts/fts_states of
         wam_node carries the same data -->
    <arg name="wrench_topic" value="/fts/wrench_stamped"/>
    <arg name="wrench_type" value="stamped"/>
    <arg name="manager" value="$(eval 'nodelet_manager' if restartable else '')"/>
    <arg name="safety" value="$(arg safety)"/>
    <arg name="lockstep" value="$(arg lockstep)"/>
    <arg name="respawn" value="$(arg restartable)"/>
    <arg name="driver_config" value="$(arg driver_config)"/>
  </include>
  <node if="$(arg restartable)" pkg="nodelet" type="nodelet" name="nodelet_manager" args="manager"
        output="screen" required="true"/>

  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz"
        args="-d $(find online_behavior_selection)/config/rviz/inspect.rviz"/>
</launch>
