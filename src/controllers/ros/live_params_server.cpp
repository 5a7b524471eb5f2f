#include "live_params_server.h"

namespace online_behavior_selection {

namespace oc = obs_controllers;

LiveParamsServer::LiveParamsServer(const ros::NodeHandle& pnh, const oc::CoreParams& startup,
                                   std::string log_name)
    : pnh_(pnh),
      log_name_(std::move(log_name)),
      live_(startup),
      live_config_(toConfig(startup, ControllerConfig::__getDefault__())),
      hard_limits_(startup.safety) {
  server_ = std::make_unique<dynamic_reconfigure::Server<ControllerConfig>>(server_mutex_, pnh_);
  // The server starts from the .cfg defaults and any same-named parameter; the values read at
  // start-up are the live ones.
  server_->updateConfig(live_config_);
  server_->setCallback([this](ControllerConfig& config, uint32_t) { onRequest(config); });
  std::lock_guard<std::mutex> lock(mutex_);
  ready_ = true;
}

LiveParamsServer::Report LiveParamsServer::report() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return report_;
}

void LiveParamsServer::onRequest(ControllerConfig& config) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!ready_) {
    // setCallback's own call: the start-up values (whatever a request before it may have set)
    config = live_config_;
    return;
  }
  const ReconfigureOutcome outcome = checkReconfigure(live_, hard_limits_, config);
  if (!outcome.accepted) {
    config = live_config_;  // the server keeps (and publishes) every previous value
    ++report_.refused;
    report_.last = "refused: " + outcome.message;
    ROS_ERROR_NAMED(log_name_, "controller: reconfigure refused, nothing changed: parameter %s/%s",
                    pnh_.getNamespace().c_str(), outcome.message.c_str());
    return;
  }
  ++report_.accepted;
  report_.last = "accepted: " + outcome.message;
  live_config_ = config;
  if (!outcome.changed) {
    ROS_INFO_NAMED(log_name_, "controller: reconfigure: no change");
    return;
  }
  live_ = outcome.params;
  slot_.put(std::make_shared<const oc::CoreParams>(outcome.params));
  ROS_INFO_NAMED(log_name_, "controller: reconfigured, from the next tick: %s",
                 outcome.message.c_str());
}

}  // namespace online_behavior_selection
