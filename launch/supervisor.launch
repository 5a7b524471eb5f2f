<launch>
  <!-- The HMM supervisor. On a real WAM: task, method and the FT topic/type of your setup. -->
  <arg name="task" default="drawer_opening"/>
  <arg name="method" default="reactive"/>
  <arg name="wrench_topic" default="/fts/fts_states"/>
  <arg name="wrench_type" default="wrench"/>  <!-- wrench (wam_node) | stamped (e.g. netft) -->
  <arg name="vision_model" default=""/>        <!-- '' = as the task file says -->
  <arg name="lockstep" default="false"/>
  <arg name="respawn" default="false" doc="true: restarted when it dies (fault episodes); false: it is required"/>
  <arg name="config" default="$(find online_behavior_selection)/config/supervisor.yaml"/>
  <arg name="overrides" default="" doc="optional parameter file loaded over config, e.g. config/tasks/drawer_opening_supervisor.yaml"/>
  <node pkg="online_behavior_selection" type="supervisor" name="supervisor" output="screen"
        required="$(eval not respawn)" respawn="$(arg respawn)">
    <rosparam command="load" file="$(arg config)"/>
    <rosparam if="$(eval overrides != '')" command="load" file="$(arg overrides)"/>
    <param name="task" value="$(arg task)"/>
    <param name="method" value="$(arg method)"/>
    <param name="wrench_topic" value="$(arg wrench_topic)"/>
    <param name="wrench_type" value="$(arg wrench_type)"/>
    <param name="vision_model" value="$(arg vision_model)"/>
    <param name="lockstep" value="$(arg lockstep)"/>
  </node>
</launch>
