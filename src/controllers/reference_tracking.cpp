#include "online_behavior_selection/controllers/reference_tracking.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace obs_controllers {
namespace {

Eigen::VectorXd toVector(const std::vector<double>& v) {
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

std::string listText(const std::vector<double>& v) {
  std::ostringstream s;
  s << "[";
  for (size_t i = 0; i < v.size(); ++i) s << (i ? ", " : "") << v[i];
  s << "]";
  return s.str();
}

}  // namespace

std::string validateTracking(const ReferenceTrackingParams& p, int dof) {
  const std::pair<const char*, const std::vector<double>*> lists[] = {
      {"position_gain", &p.position_gain},
      {"integral_gain", &p.integral_gain},
      {"max_error", &p.max_error},
      {"max_integral", &p.max_integral},
  };
  if (p.position_gain.empty()) return "";  // off: the other lists are not used
  for (const auto& [key, v] : lists) {
    const std::string name = std::string("reference_tracking/") + key;
    if (static_cast<int>(v->size()) != dof)
      return name + " = " + listText(*v) + ": must be a list of " + std::to_string(dof) +
             " numbers (one per joint)";
    for (double x : *v)
      if (!std::isfinite(x) || x < 0.0) return name + " = " + listText(*v) + ": must be >= 0";
  }
  for (int i = 0; i < dof; ++i)
    if (p.position_gain[i] > 0.0 && !(p.max_error[i] > 0.0))
      return "reference_tracking/max_error = " + listText(p.max_error) + ": joint " +
             std::to_string(i + 1) + " has a position gain, so it needs a max_error > 0";
  if (!std::isfinite(p.leak) || p.leak < 0.0)
    return "reference_tracking/leak = " + std::to_string(p.leak) + ": must be >= 0";
  if (!(p.feedforward >= 0.0 && p.feedforward <= 1.0))
    return "reference_tracking/feedforward = " + std::to_string(p.feedforward) +
           ": must be in [0, 1]";
  return "";
}

ReferenceTracker::ReferenceTracker(const ReferenceTrackingParams& params) {
  kp_ = toVector(params.position_gain);
  const auto n = kp_.size();
  enabled_ = n > 0 && kp_.maxCoeff() > 0.0;
  if (!enabled_) return;
  auto sized = [n](const std::vector<double>& v) {
    return static_cast<Eigen::Index>(v.size()) == n ? toVector(v) : Eigen::VectorXd::Zero(n);
  };
  ki_ = sized(params.integral_gain);
  max_error_ = sized(params.max_error);
  max_integral_ = sized(params.max_integral);
  leak_ = params.leak;
  feedforward_ = params.feedforward;
}

Eigen::VectorXd ReferenceTracker::track(const Eigen::VectorXd& q, const Eigen::VectorXd& nominal,
                                        double now) {
  if (!enabled_ || q.size() != kp_.size() || nominal.size() != kp_.size()) return nominal;
  const auto n = q.size();
  double dt = 0.0;
  if (!active_) {
    reference_ = q;
    integral_.setZero(n);
    last_nominal_.setZero(n);
    active_ = true;
  } else {
    dt = std::clamp(now - last_time_, 0.0, kMaxStep);
    reference_ += last_nominal_ * dt;
    // toward the measured joints: what a push (or any load the loop gave way to) moved the arm
    // by is partly accepted instead of being pulled back at full gain
    reference_ -= std::min(1.0, leak_ * dt) * (reference_ - q);
  }
  last_time_ = now;
  last_integral_ = integral_;
  error_.resize(n);
  Eigen::VectorXd out = feedforward_ * nominal;
  for (Eigen::Index i = 0; i < n; ++i) {
    double e = reference_[i] - q[i];
    const bool dragged = std::abs(e) > max_error_[i];
    if (dragged) {
      // pushed further than the tracker holds: the reference goes with the arm
      e = std::copysign(max_error_[i], e);
      reference_[i] = q[i] + e;
    }
    integral_[i] = std::clamp(integral_[i] + ki_[i] * e * dt, -max_integral_[i], max_integral_[i]);
    error_[i] = e;
    out[i] += kp_[i] * e + integral_[i];
  }
  last_nominal_ = nominal;
  if (!out.allFinite()) {
    active_ = false;
    return nominal;
  }
  return out;
}

}  // namespace obs_controllers
