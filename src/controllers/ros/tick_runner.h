// One controller tick as the nodelet runs it: the latest inputs (in lockstep, those stamped
// before the tick, lockstep_client.h), the live parameters, ControllerCore::tick, and what it
// publishes: the joint velocities (every tick), the hand inflation and ~state (on change and at
// ~state_rate). Called from the tick thread (timer mode) or the joint-state callback (lockstep),
// one tick at a time.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>

#include <ros/ros.h>
#include <std_msgs/Float64MultiArray.h>

#include "controller_diagnostics.h"
#include "ibvs_workers.h"
#include "image_input.h"
#include "input_slots.h"
#include "live_params_server.h"
#include "lockstep_client.h"
#include "online_behavior_selection/controllers/controller_core.h"

#ifdef OBS_HAVE_WAM_MSGS
#include <wam_msgs/RTJointVel.h>
#else
#include "wam_rt_joint_vel.h"
#endif

namespace online_behavior_selection {

#ifdef OBS_HAVE_WAM_MSGS
using DriverJointVel = wam_msgs::RTJointVel;
#else
using DriverJointVel = online_behavior_selection::WamRTJointVel;
#endif

// The inputs the callbacks write and the tick reads.
struct TickSources {
  LatestSlot<Stamped<Eigen::VectorXd>> joints;
  LatestSlot<Stamped<obs_controllers::Vector6d>> wrench;
  LatestSlot<Stamped<obs_controllers::CommandSpec>> command;
  StampedHistory<obs_controllers::Vector6d> wrench_history;      // lockstep only
  StampedHistory<obs_controllers::CommandSpec> command_history;  // lockstep only
  LatestSlot<obs_controllers::BallDetectionSet> balls;
};

class TickRunner {
 public:
  struct Parts {
    obs_controllers::ControllerCore* core;
    const TickSources* sources;
    ImageInput* images;
    IbvsWorkers* ibvs;
    const LiveParamsServer* live_params;
    LockstepClient* lockstep;  // null in timer mode
    ControllerDiagnostics* diagnostics;
  };
  struct Publishers {
    ros::Publisher velocity, hand, state;
  };
  // wam_driver: velocities as DriverJointVel, else Float64MultiArray (ros_control).
  TickRunner(Parts parts, Publishers pubs, bool wam_driver, int state_every, std::string log_name);

  // `stamp`: the joint state that triggers a lockstep tick (zero in timer mode).
  void run(double now, const ros::Time& stamp = ros::Time(0));
  void publishVelocities(const Eigen::VectorXd& qdot);
  // For /diagnostics: "hold (<reason>)" or the running controller's name.
  std::string lastController() const;

 private:
  void countPublished() {
    if (parts_.lockstep) parts_.lockstep->messagePublished();
  }

  const Parts parts_;
  Publishers pubs_;
  const bool wam_driver_;
  const int state_every_;
  const std::string log_name_;
  DriverJointVel velocity_msg_;
  std_msgs::Float64MultiArray velocity_array_msg_;

  mutable std::mutex mutex_;  // serialises ticks (and the diagnostics' read of last_controller_)
  uint64_t tick_count_ = 0;
  std::string last_reason_;
  std::string last_controller_ = "none yet";
  uint32_t last_sequence_ = 0;
  double last_inflation_ = -1.0;
  std::shared_ptr<const obs_controllers::CoreParams> tick_params_;  // the live ones applied last
};

}  // namespace online_behavior_selection
