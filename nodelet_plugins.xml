<library path="lib/libobs_controller_nodelet">
  <class name="online_behavior_selection/ControllerNodelet"
         type="online_behavior_selection::ControllerNodelet" base_class_type="nodelet::Nodelet">
    <description>
      Runs the controller selected by /supervisor/command (HOLD, IBVS, BALL_SERVO, IMPEDANCE) and
      streams joint velocities to the Barrett wam_node (wam_msgs/RTJointVel) at 500 Hz.
    </description>
  </class>
</library>
