#include "tick_runner.h"

#include <chrono>

#include <std_msgs/Float64.h>

#include "online_behavior_selection/ControllerState.h"

namespace online_behavior_selection {

namespace oc = obs_controllers;

TickRunner::TickRunner(Parts parts, Publishers pubs, bool wam_driver, int state_every,
                       std::string log_name)
    : parts_(parts),
      pubs_(std::move(pubs)),
      wam_driver_(wam_driver),
      state_every_(state_every),
      log_name_(std::move(log_name)) {
  const int dof = parts_.core->dof();
  velocity_msg_.velocities.assign(dof, 0.0f);
  velocity_array_msg_.data.assign(dof, 0.0);
}

std::string TickRunner::lastController() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return last_controller_;
}

void TickRunner::run(double now, const ros::Time& stamp) {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto tick_start = std::chrono::steady_clock::now();
  // Live parameters accepted since the last tick (LiveParamsServer): an atomic load, no lock.
  if (auto live = parts_.live_params->latest(); live && live != tick_params_) {
    parts_.core->setParams(*live);
    tick_params_ = std::move(live);
  }
  const bool by_stamp =
      (parts_.lockstep != nullptr);  // a tick at t = 0 sees no other node's output yet
  const auto joints = parts_.sources->joints.get();
  const auto wrench =
      by_stamp ? parts_.sources->wrench_history.before(stamp, [](const oc::Vector6d&) { return 0; })
               : parts_.sources->wrench.get();
  const auto command = by_stamp ? parts_.sources->command_history.before(
                                      stamp, [](const oc::CommandSpec& c) { return c.sequence; })
                                : parts_.sources->command.get();
  const auto balls = parts_.sources->balls.get();
  const auto camera = parts_.images->camera();
  const auto image_time = parts_.images->imageTime();
  const auto features = parts_.ibvs->features();
  const auto ibvs_law = parts_.ibvs->law();
  oc::TickInputs in;
  in.now = now;
  if (joints) in.q = &joints->value, in.joint_time = joints->time;
  if (wrench) in.wrench = &wrench->value, in.wrench_time = wrench->time;
  if (command) in.command = &command->value, in.command_time = command->time;
  in.balls = balls.get();
  in.camera = camera.get();
  in.features = features.get();
  if (image_time) in.have_image = true, in.image_time = *image_time;
  in.ibvs_law_external = !(parts_.lockstep != nullptr);
  in.ibvs_law = ibvs_law.get();

  const oc::TickOutput out = parts_.core->tick(in);
  parts_.images->setActiveView(parts_.core->activeViewIndex());
  parts_.ibvs->setActivation(parts_.core->ibvsActivation());
  publishVelocities(out.qdot);

  // Log a change of what happens, not every new age of the same stale input.
  const std::string reason_kind = out.hold_reason.substr(0, out.hold_reason.find(" ("));
  const bool log_change = out.switched || reason_kind != last_reason_;
  if (log_change) {
    if (out.holding)
      ROS_INFO_NAMED(log_name_, "controller: holding (%s)", out.hold_reason.c_str());
    else
      ROS_INFO_NAMED(log_name_, "controller: running %s '%s' (sequence %u)",
                     parts_.core->typeName(out.type), out.controller.c_str(), out.sequence);
    last_reason_ = reason_kind;
    last_controller_ = out.holding ? "hold (" + out.hold_reason + ")" : out.controller;
  }
  if (out.hand_inflation != last_inflation_ || tick_count_ % state_every_ == 0) {
    std_msgs::Float64 hand;
    hand.data = out.hand_inflation;
    pubs_.hand.publish(hand);
    countPublished();
    last_inflation_ = out.hand_inflation;
  }
  // The first tick of a new command reports at once (benchmarks/bench_switch_latency.py).
  const bool first_tick = command && out.sequence != last_sequence_;
  if (tick_count_ % state_every_ == 0 || log_change || first_tick) {
    ControllerState state;
    state.header.stamp = by_stamp ? stamp : ros::Time::now();
    state.command_sequence = out.sequence;
    if (command) state.command_stamp = command->stamp;
    state.first_tick = first_tick;
    state.active_controller = out.controller;
    state.type = static_cast<uint8_t>(out.type);
    state.error_norm = out.error_norm;
    state.joint_velocities.assign(out.qdot.data(), out.qdot.data() + out.qdot.size());
    state.saturated = out.saturation.any();
    state.holding = out.holding;
    state.hold_reason = out.hold_reason;
    pubs_.state.publish(state);
    last_sequence_ = out.sequence;
  }
  ++tick_count_;
  parts_.diagnostics->tick_time.add(
      std::chrono::duration<double>(std::chrono::steady_clock::now() - tick_start).count());
}

void TickRunner::publishVelocities(const Eigen::VectorXd& qdot) {
  countPublished();
  if (wam_driver_) {
    for (int i = 0; i < qdot.size(); ++i) velocity_msg_.velocities[i] = static_cast<float>(qdot[i]);
    pubs_.velocity.publish(velocity_msg_);
  } else {
    for (int i = 0; i < qdot.size(); ++i) velocity_array_msg_.data[i] = qdot[i];
    pubs_.velocity.publish(velocity_array_msg_);
  }
}

}  // namespace online_behavior_selection
