#include "online_behavior_selection/controllers/ibvs_controller.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace obs_controllers {

int IbvsServoController::viewIndex(const std::string& view_id) const {
  for (size_t i = 0; i < views_.size(); ++i)
    if (views_[i]->id == view_id) return static_cast<int>(i);
  return -1;
}

std::string IbvsServoController::checkCommand(const CommandSpec& cmd) const {
  if (!std::isfinite(cmd.servo_gain) || cmd.servo_gain < 0.0) {
    std::ostringstream s;
    s << "servo_gain " << cmd.servo_gain << " is not a finite value >= 0";
    return s.str();
  }
  if (cmd.target_view.empty()) return "IBVS without target_view";
  if (viewIndex(cmd.target_view) < 0) return "unknown target_view '" + cmd.target_view + "'";
  return "";
}

void IbvsServoController::starting(const CommandSpec& cmd, const ControlInput&) {
  const int index = viewIndex(cmd.target_view);  // checkCommand found it
  law_.activate(cmd, index, views_[index]);
  auto activation = std::make_shared<IbvsActivation>();
  activation->id = ++activations_;
  activation->view_index = index;
  activation->command = cmd;
  activation_ = activation;
}

void IbvsServoController::reconfigure(const CoreParams& params) {
  params_ = params.ibvs;
  law_.setParams(params.ibvs);
}

Vector6d IbvsServoController::smooth(const Vector6d& raw, const ControlInput& input) {
  const double now = input.in.now;
  if (!input.continuing) {
    twist_ = input.last_twist;
    twist_time_ = now;
  }
  const double tau = params_.twist_time_constant;
  if (tau <= 0.0) return raw;
  const double dt = std::clamp(now - twist_time_, 0.0, tau);
  twist_time_ = now;
  twist_ += dt / (tau + dt) * (raw - twist_);
  return twist_;
}

ControlResult IbvsServoController::update(const ControlInput& input) {
  const TickInputs& in = input.in;
  ControlResult result;
  if (!in.ibvs_law_external) {
    result = law_.compute(input.state, in.features, in.now);
  } else if (!in.ibvs_law || !activation_ || in.ibvs_law->activation_id != activation_->id) {
    result.hold_reason = "IBVS: servo law not computed yet";
  } else if (in.now - in.ibvs_law->time > params_.law_timeout) {
    result.hold_reason = staleReasonText("IBVS servo law", in.now - in.ibvs_law->time);
  } else {
    result = IbvsController::toTwist(input.state, *in.ibvs_law);
  }
  if (result.hold_reason.empty()) result.twist = smooth(result.twist, input);
  return result;
}

}  // namespace obs_controllers
