cmake_minimum_required(VERSION 3.16)
project(online_behavior_selection)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(catkin REQUIRED COMPONENTS
  roscpp rospy std_msgs std_srvs sensor_msgs geometry_msgs message_generation
  nodelet pluginlib cv_bridge kdl_parser)

catkin_python_setup()

add_message_files(FILES
  Belief.msg ControllerCommand.msg ControllerState.msg BallDetection.msg BallDetections.msg
  RTJointVel.msg)
add_service_files(FILES Hold.srv JointMove.srv)
generate_messages(DEPENDENCIES std_msgs geometry_msgs)

catkin_package(
  INCLUDE_DIRS include
  CATKIN_DEPENDS roscpp rospy std_msgs sensor_msgs geometry_msgs message_runtime nodelet
)

# --- C++ controllers (issue 4): core library, nodelet, node, gtests --------------------------
# (owned by the controllers work; see src/controllers/)
# --- end C++ controllers ---------------------------------------------------------------------

# Python entry points: every file in scripts/ is a two-line wrapper into src/.
file(GLOB OBS_PY_SCRIPTS "${CMAKE_CURRENT_SOURCE_DIR}/scripts/*")
catkin_install_python(PROGRAMS ${OBS_PY_SCRIPTS} DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

install(DIRECTORY launch config urdf DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
  # Tier 2 and 3: node-interface rostests and simulator/bag episodes, one per .test file.
  file(GLOB OBS_ROSTESTS RELATIVE "${CMAKE_CURRENT_SOURCE_DIR}" "test/rostest/*.test")
  foreach(t ${OBS_ROSTESTS})
    add_rostest(${t})
  endforeach()
endif()
