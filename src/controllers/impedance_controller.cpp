#include "online_behavior_selection/controllers/impedance_controller.h"

#include <algorithm>
#include <cmath>

namespace obs_controllers {
namespace {

double deadband(double value, double band) {
  if (std::abs(value) <= band) return 0.0;
  return value - std::copysign(band, value);
}

}  // namespace

void ImpedanceController::activate(const CommandSpec& cmd, const RobotState& state, double now) {
  cmd_ = cmd;
  anchor_ = state.tool;
  activated_at_ = now;
  last_compute_ = now;
  centred_ = 0.0;
  centring_released_ = false;
  for (int i = 0; i < 6; ++i)
    stiffness_[i] = cmd.stiffness[i] > 0.0 ? cmd.stiffness[i] : params_.default_stiffness[i];
}

void ImpedanceController::setParams(const ImpedanceParams& params) {
  params_ = params;
  for (int i = 0; i < 6; ++i)
    if (!(cmd_.stiffness[i] > 0.0)) stiffness_[i] = params_.default_stiffness[i];
}

double ImpedanceController::speedAt(double now) const {
  return now - activated_at_ >= cmd_.motion_delay ? cmd_.speed : 0.0;
}

double ImpedanceController::lateralLead(const RobotState& state) const {
  return state.tool.linear().col(1).dot(anchor_.translation() - state.tool.translation());
}

Vector6d ImpedanceController::toolFrameTwist(const RobotState& state, const Vector6d& wrench,
                                             double now) const {
  const Eigen::Matrix3d R = state.tool.linear();
  const Eigen::Vector3d dir =
      cmd_.speed > 0.0 ? cmd_.motion_direction.normalized() : Eigen::Vector3d::Zero().eval();
  // Errors of the anchor pose seen from the current tool frame; the anchor slides along the
  // motion direction, so its component there is not an error.
  Eigen::Vector3d e_pos = R.transpose() * (anchor_.translation() - state.tool.translation());
  e_pos -= e_pos.dot(dir) * dir;
  const Eigen::Vector3d e_rot = rotationVector(R.transpose() * anchor_.linear());
  const Eigen::Vector3d motion = speedAt(now) * dir;
  Vector6d twist;
  for (int i = 0; i < 6; ++i) {
    const bool linear = i < 3;
    const double error = linear ? e_pos[i] : e_rot[i - 3];
    if (cmd_.wrench_servo_axes[i]) {
      twist[i] = (linear ? params_.force_gain : params_.torque_gain) *
                 (wrench[i] - cmd_.desired_wrench[i]);
    } else {
      const double load =
          deadband(wrench[i], linear ? params_.force_deadband : params_.torque_deadband);
      twist[i] = (stiffness_[i] * error + load) /
                 (linear ? params_.linear_damping : params_.angular_damping);
      if (linear) twist[i] += motion[i];
    }
  }
  return twist;
}

ControlResult ImpedanceController::compute(const RobotState& state, const Vector6d& wrench,
                                           double now,
                                           const std::vector<Eigen::Vector3d>* balls_base) {
  if (cmd_.center_on_ball && balls_base) {
    const Eigen::Matrix3d R = state.tool.linear();
    const Eigen::Vector3d p_tool = state.tool.translation();
    const double held_y = (R.transpose() * (anchor_.translation() - p_tool)).y();
    double best = INFINITY, best_y = 0.0;
    for (const Eigen::Vector3d& p : *balls_base) {
      const Eigen::Vector3d b = R.transpose() * (p - p_tool);
      const double off = std::abs(b.y() - held_y);
      // ahead of the hand, and near where it is held: not a ball beside it
      if (b.x() > 0.0 && b.x() <= params_.center_reach && off <= params_.center_window &&
          off < best) {
        best = off;
        best_y = b.y();
      }
    }
    if (std::isfinite(best)) anchor_.translation() += R.col(1) * (best_y - held_y);
  }
  // A tick's step, bounded so that a late tick (a pause in the stream) does not jump.
  const double dt = std::clamp(now - last_compute_, 0.0, 0.05);
  last_compute_ = now;
  if (cmd_.center_on_contact && speedAt(now) == 0.0 &&
      -wrench[0] >= params_.contact_center_min_force) {
    const double v = std::clamp(
        params_.contact_center_gain * deadband(wrench[5], params_.contact_center_deadband),
        -params_.contact_center_max_speed, params_.contact_center_max_speed);
    // The rest place leads the hand sideways by at most contact_center_max_lead: a hand against
    // something beside it (the drawer's side wall) then presses on it with at most the stiffness
    // times that, instead of a spring wound up for as long as the torque lasts, whose friction
    // on the wall holds the lift (ball seed 5). A lead the hand already has (a push)
    // is kept, only not grown.
    const double lead = lateralLead(state);
    const double cap = params_.contact_center_max_lead;
    double step = v * dt;
    step = step > 0.0 ? std::max(0.0, std::min(step, cap - lead))
                      : std::min(0.0, std::max(step, -cap - lead));
    anchor_.translation() += state.tool.linear().col(1) * step;
    centred_ += step;
  }
  // Once the motion starts the centring is over: the rest place gives back the lead it still has
  // from the centring (at most what the centring added), so the lift does not carry a spring
  // pressing sideways on what the hand could not enter; a wall's friction would hold the lift.
  if (cmd_.center_on_contact && !centring_released_ && speedAt(now) > 0.0) {
    centring_released_ = true;
    const double lead = lateralLead(state);
    const double back =
        centred_ > 0.0 ? std::clamp(lead, 0.0, centred_) : std::clamp(lead, centred_, 0.0);
    anchor_.translation() -= state.tool.linear().col(1) * back;
  }
  ControlResult out;
  out.twist = toBaseAxes(state.tool.linear(), toolFrameTwist(state, wrench, now));
  double force_error = 0.0;
  bool any_servo = false;
  for (int i = 0; i < 3; ++i) {
    if (!cmd_.wrench_servo_axes[i]) continue;
    any_servo = true;
    force_error += std::pow(wrench[i] - cmd_.desired_wrench[i], 2);
  }
  if (any_servo) {
    out.error_norm = std::sqrt(force_error);  // N
  } else {
    Eigen::Vector3d e = anchor_.translation() - state.tool.translation();
    const Eigen::Vector3d dir_base = state.tool.linear() * cmd_.motion_direction;
    if (cmd_.speed > 0.0) e -= e.dot(dir_base.normalized()) * dir_base.normalized();
    out.error_norm = e.norm();  // m off the line
  }
  return out;
}

void ImpedanceController::reconfigure(const CoreParams& params) {
  setParams(params.impedance);
  detection_timeout_ = params.ball.detection_timeout;
  ball_radius_ = params.ball.ball_radius;
}

ControlResult ImpedanceController::update(const ControlInput& input) {
  const TickInputs& in = input.in;
  std::vector<Eigen::Vector3d> balls_base;
  const bool fresh_balls =
      cmd_.center_on_ball && in.balls && in.now - in.balls->time <= detection_timeout_;
  if (fresh_balls) balls_base = ballCentresInBase(input.state, *in.balls, in.camera, ball_radius_);
  return compute(input.state, *in.wrench, in.now, fresh_balls ? &balls_base : nullptr);
}

}  // namespace obs_controllers
