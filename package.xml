<?xml version="1.0"?>
<package format="3">
  <name>online_behavior_selection</name>
  <version>0.1.0</version>
  <description>
    Robust manipulation by online behaviour selection (Baum and Brock, "The World Is Its Own
    Best Model"): an HMM supervisor fusing wrist force-torque and bag-of-SIFT vision selects,
    every cycle, the controller of the MAP task state; a C++ nodelet (ViSP, KDL) runs it on a
    Barrett WAM through the classic wam_node interface. Ships a MuJoCo simulation of the WAM,
    drawer, soft hand, camera and FT sensor that speaks the same interface.
  </description>
  <maintainer email="dev@online-behavior-selection.invalid">online_behavior_selection developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>

  <depend>roscpp</depend>
  <depend>rospy</depend>
  <depend>std_msgs</depend>
  <depend>std_srvs</depend>
  <depend>sensor_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>diagnostic_msgs</depend>
  <depend>nodelet</depend>
  <depend>pluginlib</depend>
  <depend>cv_bridge</depend>
  <depend>kdl_parser</depend>
  <depend>eigen</depend>
  <depend>orocos_kdl</depend>
  <depend>visp</depend>
  <build_depend>message_generation</build_depend>
  <exec_depend>message_runtime</exec_depend>
  <exec_depend>robot_state_publisher</exec_depend>
  <exec_depend>rosbag</exec_depend>
  <exec_depend>tf2_ros</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-opencv</exec_depend>
  <exec_depend>python3-sklearn</exec_depend>
  <test_depend>rostest</test_depend>
  <test_depend>rosunit</test_depend>
  <test_depend>gtest</test_depend>

  <export>
    <nodelet plugin="${prefix}/nodelet_plugins.xml"/>
  </export>
</package>
