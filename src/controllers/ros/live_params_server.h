// The controller's live parameters (cfg/Controller.cfg) behind a dynamic_reconfigure server on
// the private node handle (~set_parameters, ~parameter_descriptions, ~parameter_updates).
//
// The server's callback runs on a ROS callback thread: it checks a request against the current
// parameters (its own copy, under a mutex that neither the tick nor the servo-law thread ever
// takes; checkReconfigure, controller_reconfigure.h) and puts an accepted one, immutable, in a
// slot. The tick and the servo-law thread each load that pointer (atomic, as their inputs) at the
// start of an iteration and apply it when it is new: no lock is held across a tick and the
// 500 Hz loop never waits for the callback.
#pragma once

#include <cstdint>
#include <memory>
#include <mutex>
#include <string>

#include <dynamic_reconfigure/server.h>
#include <ros/ros.h>
#include <boost/thread/recursive_mutex.hpp>

#include "controller_reconfigure.h"
#include "input_slots.h"

namespace online_behavior_selection {

class LiveParamsServer {
 public:
  // startup: the parameters read at start-up (the live ones at first; their caps the hard
  // limits). log_name: the nodelet's logger name.
  LiveParamsServer(const ros::NodeHandle& pnh, const obs_controllers::CoreParams& startup,
                   std::string log_name);
  ~LiveParamsServer() { shutdown(); }  // no callback runs on a half-destroyed object
  // Stops the server (no callback after it returns); latest() stays valid.
  void shutdown() { server_.reset(); }

  // The last accepted parameters (null before the first accepted change): atomic, no lock.
  std::shared_ptr<const obs_controllers::CoreParams> latest() const { return slot_.get(); }

  struct Report {
    std::string last = "none";
    uint64_t accepted = 0, refused = 0;
  };
  Report report() const;  // for /diagnostics

 private:
  void onRequest(ControllerConfig& config);

  const ros::NodeHandle pnh_;
  const std::string log_name_;
  mutable std::mutex mutex_;          // callback <-> diagnostics timer
  obs_controllers::CoreParams live_;  // last accepted (start-up values at first)
  ControllerConfig live_config_;      // the same, as the server's config (for refusals)
  const obs_controllers::SafetyParams hard_limits_;  // the caps read at start-up
  bool ready_ = false;  // false during setCallback's first call (the start-up values)
  Report report_;
  LatestSlot<obs_controllers::CoreParams> slot_;  // callback -> tick and servo-law thread
  // The server's own lock (held during its callback); ours, so that updateConfig at start-up
  // shares it.
  boost::recursive_mutex server_mutex_;
  std::unique_ptr<dynamic_reconfigure::Server<ControllerConfig>> server_;
};

}  // namespace online_behavior_selection
