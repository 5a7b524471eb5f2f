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

  <!-- Every dependency under its rosdep key: ROS packages of the noetic distribution, system
       keys of ros/rosdistro's rosdep/base.yaml and python.yaml. tools/debian_packages.py maps
       each key to its Debian 12 packages and writes tools/debian-packages.txt from this file;
       test/unit/test_package_dependencies.py fails when the code uses something not listed. -->
  <buildtool_depend>catkin</buildtool_depend>
  <!-- setup.py (catkin_python_setup) -->
  <buildtool_depend>python3-catkin-pkg</buildtool_depend>
  <buildtool_depend>python3-setuptools</buildtool_depend>

  <!-- C++ and Python -->
  <depend>roscpp</depend>
  <depend>rospy</depend>
  <depend>std_msgs</depend>
  <depend>std_srvs</depend>
  <depend>sensor_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>diagnostic_msgs</depend>
  <depend>diagnostic_updater</depend>
  <depend>dynamic_reconfigure</depend>
  <depend>nodelet</depend>
  <depend>pluginlib</depend>
  <depend>cv_bridge</depend>
  <depend>kdl_parser</depend>
  <depend>visp</depend>
  <depend>eigen</depend>
  <depend>boost</depend>
  <depend>liborocos-kdl-dev</depend>
  <depend>liburdfdom-dev</depend>
  <depend>libopencv-dev</depend>
  <!-- wam_msgs (the Barrett driver's messages) is optional: CMakeLists.txt uses it when found,
       else the nodelet serialises the same RTJointVel message itself; not in any ROS 1 release. -->
  <build_depend>message_generation</build_depend>
  <exec_depend>message_runtime</exec_depend>

  <!-- the nodes, launch files and episode runner -->
  <exec_depend>rosgraph</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>rosmaster</exec_depend>
  <exec_depend>roslaunch</exec_depend>
  <exec_depend>rosbash</exec_depend>
  <exec_depend>rosbag</exec_depend>
  <exec_depend>message_filters</exec_depend>
  <exec_depend>tf2_ros</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>robot_state_publisher</exec_depend>
  <exec_depend>rviz</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-opencv</exec_depend>
  <exec_depend>python3-sklearn</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <!-- PyPI only: tools/requirements-venv.txt installs them into the venv (tools/setup.sh).
       ray (the optional Ray backend of scripts/evaluate) has no rosdep key and is listed there only. -->
  <exec_depend>python3-mujoco-pip</exec_depend>
  <exec_depend>python3-rosbags-pip</exec_depend>

  <!-- tests, benchmarks and development tools (tools/test.sh) -->
  <test_depend>rostest</test_depend>
  <test_depend>rosunit</test_depend>
  <test_depend>rosparam</test_depend>
  <test_depend>gtest</test_depend>
  <test_depend>python3-rospkg</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <test_depend>python3-scipy</test_depend>
  <test_depend>xvfb</test_depend>
  <test_depend>imagemagick</test_depend>
  <test_depend>clang-format</test_depend>
  <test_depend>python3-ruff-pip</test_depend>

  <export>
    <nodelet plugin="${prefix}/nodelet_plugins.xml"/>
  </export>
</package>
