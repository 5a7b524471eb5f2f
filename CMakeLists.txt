cmake_minimum_required(VERSION 3.16)
project(online_behavior_selection)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(catkin REQUIRED COMPONENTS
  roscpp rospy std_msgs std_srvs sensor_msgs geometry_msgs diagnostic_msgs message_generation
  nodelet pluginlib cv_bridge kdl_parser dynamic_reconfigure)

catkin_python_setup()

add_message_files(FILES
  Belief.msg ControllerCommand.msg ControllerState.msg BallDetection.msg BallDetections.msg
  RTJointVel.msg IbvsFeatures.msg)
add_service_files(FILES Hold.srv JointMove.srv StateRequest.srv OperatorRequest.srv)
generate_messages(DEPENDENCIES std_msgs geometry_msgs)
# parameters that may change while a node runs (cfg/*.cfg; Python and C++ config types)
generate_dynamic_reconfigure_options(cfg/Supervisor.cfg cfg/Controller.cfg)

catkin_package(
  INCLUDE_DIRS include
  CATKIN_DEPENDS roscpp rospy std_msgs sensor_msgs geometry_msgs message_runtime nodelet
    dynamic_reconfigure
)

# --- C++ controllers: core library, nodelet, node, gtests ------------------------------------
# (see src/controllers/ and doc/controllers.md)
find_package(Eigen3 REQUIRED)
find_package(orocos_kdl REQUIRED)
find_package(urdfdom REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs features2d calib3d)
find_package(VISP REQUIRED COMPONENTS visp_core visp_vs visp_visual_features)
find_package(wam_msgs QUIET)

# Pure core: Eigen, KDL (+ kdl_parser/urdfdom to read the URDF), ViSP, OpenCV; no roscpp.
add_library(obs_controllers_core
  src/controllers/kinematics.cpp src/controllers/safety.cpp src/controllers/types.cpp
  src/controllers/reference_tracking.cpp src/controllers/ibvs.cpp
  # the controllers (controller.h), one file each, and the registry of their type codes
  src/controllers/controller.cpp src/controllers/controller_registry.cpp
  src/controllers/motion_common.cpp src/controllers/impedance_controller.cpp
  src/controllers/ball_servo_controller.cpp src/controllers/ibvs_controller.cpp
  src/controllers/controller_core.cpp)
target_include_directories(obs_controllers_core PUBLIC include)
target_include_directories(obs_controllers_core SYSTEM PUBLIC
  ${EIGEN3_INCLUDE_DIR} ${orocos_kdl_INCLUDE_DIRS} ${kdl_parser_INCLUDE_DIRS}
  ${urdfdom_INCLUDE_DIRS} ${OpenCV_INCLUDE_DIRS} ${VISP_INCLUDE_DIRS})
target_link_libraries(obs_controllers_core PUBLIC
  ${kdl_parser_LIBRARIES} ${orocos_kdl_LIBRARIES} ${urdfdom_LIBRARIES} ${OpenCV_LIBS}
  ${VISP_LIBRARIES})
target_compile_options(obs_controllers_core PRIVATE -Wall -Wextra)
set_target_properties(obs_controllers_core PROPERTIES POSITION_INDEPENDENT_CODE ON)

# Thin ROS layer: the nodelet, and a standalone node that loads it through nodelet::Loader.
add_library(obs_controller_nodelet src/controllers/ros/controller_nodelet.cpp
  src/controllers/ros/tick_runner.cpp src/controllers/ros/lockstep_client.cpp
  src/controllers/ros/image_input.cpp src/controllers/ros/ibvs_workers.cpp
  src/controllers/ros/controller_diagnostics.cpp src/controllers/ros/live_params_server.cpp
  src/controllers/ros/controller_reconfigure.cpp)
target_include_directories(obs_controller_nodelet SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
target_link_libraries(obs_controller_nodelet obs_controllers_core ${catkin_LIBRARIES})
# ControllerConfig.h (cfg/Controller.cfg) is generated
add_dependencies(obs_controller_nodelet ${${PROJECT_NAME}_EXPORTED_TARGETS} ${PROJECT_NAME}_gencfg)
target_compile_options(obs_controller_nodelet PRIVATE -Wall -Wextra)
if(wam_msgs_FOUND)
  target_compile_definitions(obs_controller_nodelet PRIVATE OBS_HAVE_WAM_MSGS=1)
  target_include_directories(obs_controller_nodelet SYSTEM PRIVATE ${wam_msgs_INCLUDE_DIRS})
endif()

add_executable(controller_node src/controllers/ros/controller_node.cpp)
target_include_directories(controller_node SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
target_link_libraries(controller_node ${catkin_LIBRARIES})

# Benchmark: tick compute time and IBVS image-processing latency (benchmarks/bench_controller.sh).
add_executable(bench_controller benchmarks/bench_controller.cpp)
target_link_libraries(bench_controller obs_controllers_core)
target_include_directories(bench_controller PRIVATE test/unit/cpp)  # synthetic IBVS scene
target_compile_definitions(bench_controller PRIVATE
  OBS_URDF_PATH="${CMAKE_CURRENT_SOURCE_DIR}/urdf/wam7_softhand.urdf")

install(TARGETS obs_controllers_core obs_controller_nodelet
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_GLOBAL_BIN_DESTINATION})
install(TARGETS controller_node bench_controller
  RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY include/${PROJECT_NAME}/controllers
  DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
install(FILES nodelet_plugins.xml DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  file(GLOB OBS_CONTROLLER_GTESTS "${CMAKE_CURRENT_SOURCE_DIR}/test/unit/cpp/test_*.cpp")
  foreach(src ${OBS_CONTROLLER_GTESTS})
    get_filename_component(name ${src} NAME_WE)
    catkin_add_gtest(controllers_${name} ${src} test/unit/cpp/gtest_main.cpp)
    target_link_libraries(controllers_${name} obs_controllers_core)
    target_compile_definitions(controllers_${name} PRIVATE
      OBS_URDF_PATH="${CMAKE_CURRENT_SOURCE_DIR}/urdf/wam7_softhand.urdf")
  endforeach()
  # The live parameters' table against cfg/Controller.cfg (the generated ControllerConfig).
  catkin_add_gtest(controllers_test_controller_reconfigure
    test/unit/cpp/ros/test_controller_reconfigure.cpp test/unit/cpp/gtest_main.cpp
    src/controllers/ros/controller_reconfigure.cpp)
  target_include_directories(controllers_test_controller_reconfigure PRIVATE src/controllers/ros)
  target_include_directories(controllers_test_controller_reconfigure SYSTEM PRIVATE
    ${catkin_INCLUDE_DIRS})
  target_link_libraries(controllers_test_controller_reconfigure obs_controllers_core
    ${catkin_LIBRARIES})
  add_dependencies(controllers_test_controller_reconfigure ${PROJECT_NAME}_gencfg)
endif()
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
