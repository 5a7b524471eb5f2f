// Standalone node: loads the same ControllerNodelet in-process through nodelet::Loader, so the
// node and the nodelet are one implementation.
#include <nodelet/loader.h>
#include <ros/ros.h>

#include <exception>

int main(int argc, char** argv) {
  ros::init(argc, argv, "controller");
  nodelet::Loader loader(false);  // no load/unload services: this process runs one nodelet
  const nodelet::M_string remappings(ros::names::getRemappings());
  const nodelet::V_string nodelet_argv(argv + 1, argv + argc);
  bool loaded = false;
  try {
    loaded = loader.load(ros::this_node::getName(), "online_behavior_selection/ControllerNodelet",
                         remappings, nodelet_argv);
  } catch (const std::exception& e) {
    ROS_FATAL("controller: %s", e.what());
  }
  if (!loaded) {
    ROS_FATAL("controller: could not start online_behavior_selection/ControllerNodelet");
    return 1;
  }
  ros::AsyncSpinner spinner(2);  // callbacks of the nodelet's (single-threaded) queues
  spinner.start();
  ros::waitForShutdown();
  return 0;
}
