#include "online_behavior_selection/controllers/safety.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <vector>

namespace obs_controllers {

SafetyLimiter::SafetyLimiter(const JointLimits& limits, const SafetyParams& params)
    : limits_(limits) {
  setParams(params);
}

void SafetyLimiter::setParams(const SafetyParams& params) {
  params_ = params;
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

double SafetyLimiter::workspaceRamp(int axis, double position, double speed) const {
  const double lo = params_.workspace_min[axis], hi = params_.workspace_max[axis];
  const double room = speed > 0.0 ? hi - position : position - lo;  // to the face ahead
  const double band = params_.workspace_band;
  return band > 0.0 ? std::clamp(room / band, 0.0, 1.0) : (room > 0.0 ? 1.0 : 0.0);
}

Vector6d SafetyLimiter::limitWorkspace(const Eigen::Vector3d& tool_position, const Vector6d& twist,
                                       SaturationFlags* flags) const {
  Vector6d out = twist;
  const double full = params_.max_linear_speed;
  const double recover = params_.workspace_recovery_gain;
  for (int a = 0; a < 3; ++a) {
    const double lo = params_.workspace_min[a], hi = params_.workspace_max[a];
    const double p = tool_position[a];
    double v = out[a];
    // Clear of the band the component is left to capTwist (exactly unchanged), so the box
    // changes nothing away from its faces.
    const double ramp = workspaceRamp(a, p, v);
    if (ramp < 1.0 && std::abs(v) > ramp * full) v = std::copysign(ramp * full, v);
    if (recover > 0.0 && p > hi) {
      v = std::min(v, -std::min(recover * (p - hi), full));
    } else if (recover > 0.0 && p < lo) {
      v = std::max(v, std::min(recover * (lo - p), full));
    }
    if (v != out[a]) out[a] = v, flags->workspace = true;
  }
  return out;
}

Eigen::VectorXd SafetyLimiter::keepInWorkspace(const Eigen::Vector3d& tool_position,
                                               const Matrix6Xd& jacobian,
                                               const Eigen::VectorXd& qdot,
                                               SaturationFlags* flags) const {
  const Eigen::Vector3d v = (jacobian * qdot).head<3>();
  const double full = params_.max_linear_speed;
  double scale = 1.0;
  for (int a = 0; a < 3; ++a) {
    const double ramp = workspaceRamp(a, tool_position[a], v[a]);
    const double allowed = ramp * full;
    if (ramp < 1.0 && std::abs(v[a]) > allowed + kWorkspaceSpeedTolerance)
      scale = std::min(scale, allowed / std::abs(v[a]));
  }
  if (scale >= 1.0) return qdot;
  flags->workspace = true;
  return qdot * scale;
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
  return dampedLeastSquares(jacobian, twist, dampingAt(jacobian));
}

Eigen::VectorXd SafetyLimiter::dampedLeastSquares(const Matrix6Xd& jacobian, const Vector6d& twist,
                                                  double lambda_squared) const {
  Eigen::Matrix<double, 6, 6> jjt = jacobian * jacobian.transpose();
  jjt.diagonal().array() += lambda_squared;
  return jacobian.transpose() * jjt.ldlt().solve(twist);
}

double SafetyLimiter::dampingAt(const Matrix6Xd& jacobian) const {
  if (params_.dls_singular_region <= 0.0 || params_.dls_damping_max <= 0.0)
    return dampingSquared(0.0);  // constant lambda: no eigen-solve
  // J J^T is symmetric 6x6: its smallest eigenvalue is sigma_min^2, cheaper than an SVD of J.
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eig(
      jacobian * jacobian.transpose(), Eigen::EigenvaluesOnly);
  return dampingSquared(std::max(0.0, eig.eigenvalues()[0]));  // ascending
}

double SafetyLimiter::dampingSquared(double sigma_min_squared) const {
  double lambda_squared = params_.dls_damping * params_.dls_damping;
  const double region = params_.dls_singular_region;
  if (region <= 0.0 || params_.dls_damping_max <= 0.0) return lambda_squared;
  const double closeness = 1.0 - sigma_min_squared / (region * region);
  if (closeness > 0.0)
    lambda_squared += closeness * params_.dls_damping_max * params_.dls_damping_max;
  return lambda_squared;
}

Eigen::VectorXd SafetyLimiter::limitAvoidance(const Eigen::VectorXd& q,
                                              const Matrix6Xd& jacobian) const {
  const int n = static_cast<int>(q.size());
  Eigen::VectorXd away = Eigen::VectorXd::Zero(n);
  const double band = params_.limit_avoidance_band;
  if (band <= 0.0 || params_.limit_avoidance_gain <= 0.0) return away;
  bool any = false;
  for (int i = 0; i < n; ++i) {
    const double to_upper = limits_.upper[i] - q[i];
    const double to_lower = q[i] - limits_.lower[i];
    // the nearer limit; a joint whose band covers its whole range is left alone
    if (to_upper < band && to_upper < to_lower) away[i] = -(band - to_upper);
    if (to_lower < band && to_lower <= to_upper) away[i] = band - to_lower;
    away[i] = std::clamp(params_.limit_avoidance_gain * away[i], -velocity_limits_[i],
                         velocity_limits_[i]);
    any = any || away[i] != 0.0;
  }
  if (!any) return away;
  // Remove what the tool would see: the components along the right singular vectors of J whose
  // singular values are not negligible. The damped inverse's projector (I - J# J) is not
  // idempotent and let the tool creep ~1 mm/s.
  const Eigen::JacobiSVD<Matrix6Xd> svd(jacobian, Eigen::ComputeThinV);
  const Eigen::VectorXd& sigma = svd.singularValues();
  Eigen::VectorXd out = away;
  for (int k = 0; k < sigma.size(); ++k) {
    if (sigma[k] < kNullSpaceSingularValue) break;  // sorted, largest first
    const Eigen::VectorXd v = svd.matrixV().col(k);
    out -= v.dot(away) * v;
  }
  return out;
}

double SafetyLimiter::clampToLimit(const Eigen::VectorXd& q, int i, double v) const {
  const double margin = params_.joint_limit_margin;
  double out = v;
  const double room = out > 0.0 ? limits_.upper[i] - q[i] : q[i] - limits_.lower[i];
  // allowed speed toward the limit: full beyond 2*margin, zero at (and inside) margin
  const double ramp =
      margin > 0.0 ? std::clamp((room - margin) / margin, 0.0, 1.0) : (room > 0.0 ? 1.0 : 0.0);
  const double allowed = ramp * velocity_limits_[i];
  if (std::abs(out) > allowed) out = std::copysign(allowed, out);
  // Inside the margin on either side: at least the recovery speed away from that limit.
  const double depth_upper = margin - (limits_.upper[i] - q[i]);
  const double depth_lower = margin - (q[i] - limits_.lower[i]);
  const double recover = params_.joint_limit_recovery_gain;
  if (recover > 0.0 && depth_upper > 0.0) {
    out = std::min(out, -std::min(recover * depth_upper, velocity_limits_[i]));
  } else if (recover > 0.0 && depth_lower > 0.0) {
    out = std::max(out, std::min(recover * depth_lower, velocity_limits_[i]));
  }
  return out;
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
  for (int i = 0; i < out.size(); ++i) {
    const double clamped = clampToLimit(q, i, out[i]);
    if (clamped != out[i]) out[i] = clamped, flags->joint_limit = true;
  }
  return out;
}

Eigen::VectorXd SafetyLimiter::resolveWithLimits(const Eigen::VectorXd& q,
                                                 const Matrix6Xd& jacobian,
                                                 const Vector6d& twist) const {
  // With resolve_clamped_joints, a joint over its velocity cap or the margin ramp is fixed at its
  // clamped velocity and taken out of the Jacobian, and the rest of the twist is solved again
  // with the other joints. Why (ball task): near J2 = 0 (J1 and J3 nearly aligned)
  // the DLS asked J1 and J3 for large opposite velocities; scaled down uniformly to the cap, the
  // whole motion became that spin, so the arm stayed near the alignment and wound J1 and J3 up
  // to their limits, where J1's share of every later twist was dropped and the pointing-down
  // hand turned about its axis. Fixed at the cap instead, the other joints make up the twist
  // and J2 leaves the alignment.
  const Eigen::VectorXd avoid = limitAvoidance(q, jacobian);
  // lambda from the arm's whole Jacobian, once: the re-solve's Jacobians, with the fixed joints'
  // columns zeroed, are rank-deficient by construction, not near a singularity of the arm.
  const double lambda_squared = dampingAt(jacobian);
  // Off: one pass; limitJoints then scales and clamps.
  if (!params_.resolve_clamped_joints)
    return avoid + dampedLeastSquares(jacobian, twist - jacobian * avoid, lambda_squared);
  const int n = static_cast<int>(q.size());
  Matrix6Xd free_jacobian = jacobian;
  Eigen::VectorXd fixed = Eigen::VectorXd::Zero(n);
  std::vector<bool> clamped(n, false);
  Eigen::VectorXd qdot = Eigen::VectorXd::Zero(n);
  for (int pass = 0; pass <= n; ++pass) {
    Eigen::VectorXd preset = fixed;
    for (int i = 0; i < n; ++i)
      if (!clamped[i]) preset[i] = avoid[i];
    qdot = preset + dampedLeastSquares(free_jacobian, twist - jacobian * preset, lambda_squared);
    bool more = false;
    for (int i = 0; i < n; ++i) {
      if (clamped[i]) continue;
      const double limited = clampToLimit(q, i, qdot[i]);
      if (std::abs(limited - qdot[i]) <= 1e-12) continue;
      clamped[i] = more = true;
      fixed[i] = limited;
      free_jacobian.col(i).setZero();
    }
    if (!more) break;
  }
  return qdot;
}

Eigen::VectorXd SafetyLimiter::limitAcceleration(const Eigen::VectorXd& previous,
                                                 const Eigen::VectorXd& qdot, double dt,
                                                 double max_acceleration,
                                                 SaturationFlags* flags) const {
  if (max_acceleration <= 0.0 || previous.size() != qdot.size()) return qdot;
  if (!previous.allFinite() || !qdot.allFinite()) return Eigen::VectorXd::Zero(qdot.size());
  const double allowed = max_acceleration * std::clamp(dt, 0.0, kMaxAccelerationStep);
  const Eigen::VectorXd step = qdot - previous;
  const double largest = step.cwiseAbs().maxCoeff();
  if (largest <= allowed) return qdot;
  flags->acceleration = true;
  return previous + step * (allowed / largest);
}

Eigen::VectorXd SafetyLimiter::capToolMotion(const Matrix6Xd& jacobian, const Eigen::VectorXd& qdot,
                                             SaturationFlags* flags) const {
  const Vector6d twist = jacobian * qdot;
  const double linear = twist.head<3>().norm(), angular = twist.tail<3>().norm();
  double scale = 1.0;
  if (linear > params_.max_linear_speed) scale = params_.max_linear_speed / linear;
  if (angular > params_.max_angular_speed)
    scale = std::min(scale, params_.max_angular_speed / angular);
  if (scale >= 1.0) return qdot;
  flags->cartesian = true;
  return qdot * scale;
}

Eigen::VectorXd SafetyLimiter::toJointVelocities(const Eigen::VectorXd& q,
                                                 const Matrix6Xd& jacobian, const Vector6d& twist,
                                                 SaturationFlags* flags,
                                                 const Eigen::Vector3d* contact_force,
                                                 const Eigen::Vector3d* tool_position) const {
  if (!twist.allFinite() || !q.allFinite()) return Eigen::VectorXd::Zero(q.size());
  if (contact_force && !contact_force->allFinite()) return Eigen::VectorXd::Zero(q.size());
  if (tool_position && !tool_position->allFinite()) return Eigen::VectorXd::Zero(q.size());
  const Vector6d guarded = contact_force ? guardContactForce(twist, *contact_force, flags) : twist;
  const Vector6d boxed = tool_position ? limitWorkspace(*tool_position, guarded, flags) : guarded;
  const Vector6d capped = capTwist(boxed, flags);
  Eigen::VectorXd qdot = limitJoints(q, resolveWithLimits(q, jacobian, capped), flags);
  // The joint rules can bend the motion the twist asked for (linear drawer baseline:
  // J2, J4 and J6 at their margins while pulling, and the tool sank 6 cm through the box's
  // floor), so the box is checked again on the motion the joints will make.
  if (tool_position) qdot = keepInWorkspace(*tool_position, jacobian, qdot, flags);
  if (!qdot.allFinite()) return Eigen::VectorXd::Zero(q.size());
  return qdot;
}

}  // namespace obs_controllers
