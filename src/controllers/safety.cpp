#include "online_behavior_selection/controllers/safety.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>

namespace obs_controllers {

SafetyLimiter::SafetyLimiter(const JointLimits& limits, const SafetyParams& params)
    : limits_(limits), params_(params) {
  velocity_limits_ = limits_.velocity.cwiseMin(params_.max_joint_velocity);
}

Vector6d SafetyLimiter::guardContactForce(const Vector6d& twist, const Eigen::Vector3d& force,
                                          SaturationFlags* flags) const {
  const double magnitude = force.norm();
  if (!forceGuardEnabled() || !(magnitude > params_.max_contact_force)) return twist;
  flags->force_guard = true;
  const Eigen::Vector3d away = force / magnitude;  // the environment pushes the tool this way
  Vector6d out = twist;
  const double along = out.head<3>().dot(away);
  if (along < 0.0) out.head<3>() -= along * away;  // no motion into the contact
  out.head<3>() += params_.force_backoff_speed * away;
  return out;
}

Vector6d SafetyLimiter::capTwist(const Vector6d& twist, SaturationFlags* flags) const {
  const double linear = twist.head<3>().norm();
  const double angular = twist.tail<3>().norm();
  double scale = 1.0;
  if (linear > params_.max_linear_speed) scale = params_.max_linear_speed / linear;
  if (angular > params_.max_angular_speed)
    scale = std::min(scale, params_.max_angular_speed / angular);
  if (scale < 1.0) flags->cartesian = true;
  return twist * scale;
}

Eigen::VectorXd SafetyLimiter::dampedLeastSquares(const Matrix6Xd& jacobian,
                                                  const Vector6d& twist) const {
  Eigen::Matrix<double, 6, 6> jjt = jacobian * jacobian.transpose();
  jjt.diagonal().array() += params_.dls_damping * params_.dls_damping;
  return jacobian.transpose() * jjt.ldlt().solve(twist);
}

Eigen::VectorXd SafetyLimiter::limitJoints(const Eigen::VectorXd& q, const Eigen::VectorXd& qdot,
                                           SaturationFlags* flags) const {
  // One factor for all joints keeps the direction of motion.
  double scale = 1.0;
  for (int i = 0; i < qdot.size(); ++i) {
    if (std::abs(qdot[i]) > velocity_limits_[i])
      scale = std::min(scale, velocity_limits_[i] / std::abs(qdot[i]));
  }
  Eigen::VectorXd out = qdot * scale;
  if (scale < 1.0) flags->joint_velocity = true;
  const double margin = params_.joint_limit_margin;
  for (int i = 0; i < out.size(); ++i) {
    const double room = out[i] > 0.0 ? limits_.upper[i] - q[i] : q[i] - limits_.lower[i];
    // allowed speed toward the limit: full beyond 2*margin, zero at (and inside) margin
    const double ramp =
        margin > 0.0 ? std::clamp((room - margin) / margin, 0.0, 1.0) : (room > 0.0 ? 1.0 : 0.0);
    const double allowed = ramp * velocity_limits_[i];
    if (std::abs(out[i]) > allowed) {
      out[i] = std::copysign(allowed, out[i]);
      flags->joint_limit = true;
    }
    // Inside the margin on either side: at least the recovery speed away from that limit.
    const double depth_upper = margin - (limits_.upper[i] - q[i]);
    const double depth_lower = margin - (q[i] - limits_.lower[i]);
    const double recover = params_.joint_limit_recovery_gain;
    if (recover > 0.0 && depth_upper > 0.0) {
      const double away = -std::min(recover * depth_upper, velocity_limits_[i]);
      if (out[i] > away) out[i] = away, flags->joint_limit = true;
    } else if (recover > 0.0 && depth_lower > 0.0) {
      const double away = std::min(recover * depth_lower, velocity_limits_[i]);
      if (out[i] < away) out[i] = away, flags->joint_limit = true;
    }
  }
  return out;
}

Eigen::VectorXd SafetyLimiter::limitAcceleration(const Eigen::VectorXd& previous,
                                                 const Eigen::VectorXd& qdot, double dt,
                                                 SaturationFlags* flags) const {
  if (params_.max_joint_acceleration <= 0.0 || previous.size() != qdot.size()) return qdot;
  if (!previous.allFinite() || !qdot.allFinite()) return Eigen::VectorXd::Zero(qdot.size());
  const double allowed = params_.max_joint_acceleration * std::clamp(dt, 0.0, kMaxAccelerationStep);
  const Eigen::VectorXd step = qdot - previous;
  const double largest = step.cwiseAbs().maxCoeff();
  if (largest <= allowed) return qdot;
  flags->acceleration = true;
  return previous + step * (allowed / largest);
}

Eigen::VectorXd SafetyLimiter::toJointVelocities(const Eigen::VectorXd& q,
                                                 const Matrix6Xd& jacobian, const Vector6d& twist,
                                                 SaturationFlags* flags,
                                                 const Eigen::Vector3d* contact_force) const {
  if (!twist.allFinite() || !q.allFinite()) return Eigen::VectorXd::Zero(q.size());
  if (contact_force && !contact_force->allFinite()) return Eigen::VectorXd::Zero(q.size());
  const Vector6d guarded = contact_force ? guardContactForce(twist, *contact_force, flags) : twist;
  const Vector6d capped = capTwist(guarded, flags);
  const Eigen::VectorXd qdot = limitJoints(q, dampedLeastSquares(jacobian, capped), flags);
  if (!qdot.allFinite()) return Eigen::VectorXd::Zero(q.size());
  return qdot;
}

}  // namespace obs_controllers
