#include "online_behavior_selection/controllers/types.h"

#include <cmath>
#include <sstream>

namespace obs_controllers {
namespace {

std::string num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

}  // namespace

bool sameSelection(const CommandSpec& a, const CommandSpec& b) {
  return a.sequence == b.sequence && a.type == b.type && a.controller == b.controller &&
         a.state == b.state && a.target_view == b.target_view;
}

std::string validateParams(const CoreParams& p) {
  auto positive = [](const char* key, double v) -> std::string {
    return std::isfinite(v) && v > 0.0 ? "" : std::string(key) + " = " + num(v) + ": must be > 0";
  };
  auto non_negative = [](const char* key, double v) -> std::string {
    return std::isfinite(v) && v >= 0.0 ? "" : std::string(key) + " = " + num(v) + ": must be >= 0";
  };
  const std::string checks[] = {
      positive("max_joint_velocity", p.safety.max_joint_velocity),
      positive("max_linear_speed", p.safety.max_linear_speed),
      positive("max_angular_speed", p.safety.max_angular_speed),
      non_negative("joint_limit_margin", p.safety.joint_limit_margin),
      non_negative("joint_limit_recovery_gain", p.safety.joint_limit_recovery_gain),
      non_negative("dls_damping", p.safety.dls_damping),
      non_negative("dls_singular_region", p.safety.dls_singular_region),
      non_negative("dls_damping_max", p.safety.dls_damping_max),
      non_negative("limit_avoidance_band", p.safety.limit_avoidance_band),
      non_negative("limit_avoidance_gain", p.safety.limit_avoidance_gain),
      non_negative("max_contact_force", p.safety.max_contact_force),
      non_negative("force_backoff_speed", p.safety.force_backoff_speed),
      non_negative("max_joint_acceleration", p.safety.max_joint_acceleration),
      non_negative("workspace_band", p.safety.workspace_band),
      non_negative("workspace_recovery_gain", p.safety.workspace_recovery_gain),
      positive("joint_state_timeout", p.joint_state_timeout),
      positive("wrench_timeout", p.wrench_timeout),
      positive("image_timeout", p.image_timeout),
      non_negative("command_timeout", p.command_timeout),
      positive("impedance/linear_damping", p.impedance.linear_damping),
      positive("impedance/angular_damping", p.impedance.angular_damping),
      non_negative("impedance/force_gain", p.impedance.force_gain),
      non_negative("impedance/torque_gain", p.impedance.torque_gain),
      non_negative("impedance/force_deadband", p.impedance.force_deadband),
      non_negative("impedance/torque_deadband", p.impedance.torque_deadband),
      positive("impedance/center_reach", p.impedance.center_reach),
      non_negative("impedance/center_window", p.impedance.center_window),
      non_negative("impedance/contact_center_gain", p.impedance.contact_center_gain),
      positive("impedance/contact_center_min_force", p.impedance.contact_center_min_force),
      non_negative("impedance/contact_center_deadband", p.impedance.contact_center_deadband),
      positive("impedance/contact_center_max_speed", p.impedance.contact_center_max_speed),
      positive("impedance/contact_center_max_lead", p.impedance.contact_center_max_lead),
      non_negative("ball_servo/xy_gain", p.ball.xy_gain),
      non_negative("ball_servo/orientation_gain", p.ball.orientation_gain),
      positive("ball_servo/max_xy_speed", p.ball.max_xy_speed),
      positive("ball_servo/force_guard", p.ball.force_guard),
      positive("ball_servo/detection_timeout", p.ball.detection_timeout),
      positive("ball_servo/descend_within", p.ball.descend_within),
      positive("ball_servo/approach_height", p.ball.approach_height),
      positive("ball_servo/approach_band", p.ball.approach_band),
      positive("ball_servo/search_height", p.ball.search_height),
      non_negative("ball_servo/search_forward", p.ball.search_forward),
      non_negative("ball_servo/search_sweep", p.ball.search_sweep),
      positive("ball_servo/search_step", p.ball.search_step),
      non_negative("ball_servo/seen_memory", p.ball.seen_memory),
      positive("ball_servo/looked_for", p.ball.looked_for),
      positive("ball_servo/seen_max_tilt", p.ball.seen_max_tilt),
      non_negative("ball_servo/target_memory", p.ball.target_memory),
      positive("ball_servo/same_ball", p.ball.same_ball),
      positive("ball_servo/blocked_after", p.ball.blocked_after),
      non_negative("ball_servo/blocked_memory", p.ball.blocked_memory),
      positive("ball_servo/ball_radius", p.ball.ball_radius),
      positive("ibvs/default_gain", p.ibvs.default_gain),
      positive("ibvs/image_scale", p.ibvs.image_scale),
      positive("ibvs/memory_max_age", p.ibvs.memory_max_age),
      non_negative("ibvs/min_depth", p.ibvs.min_depth),
      positive("ibvs/law_timeout", p.ibvs.law_timeout),
      non_negative("ibvs/twist_time_constant", p.ibvs.twist_time_constant),
      non_negative("ibvs/law_damping", p.ibvs.law_damping),
      non_negative("ibvs/max_joint_acceleration", p.ibvs.max_joint_acceleration),
  };
  for (const auto& c : checks)
    if (!c.empty()) return c;
  for (int i = 0; i < 6; ++i)
    if (!std::isfinite(p.impedance.default_stiffness[i]) || p.impedance.default_stiffness[i] < 0)
      return "impedance/default_stiffness[" + std::to_string(i) +
             "] = " + num(p.impedance.default_stiffness[i]) + ": must be >= 0";
  for (int i = 0; i < 3; ++i) {
    const double lo = p.safety.workspace_min[i], hi = p.safety.workspace_max[i];
    // NaN fails the comparison; +-inf are allowed (the default box is off)
    if (!(lo < hi))
      return "workspace/min[" + std::to_string(i) + "] = " + num(lo) +
             ": must be < workspace/max[" + std::to_string(i) + "] (" + num(hi) + ")";
  }
  if (p.ball.search_height < p.ball.approach_height)
    return "ball_servo/search_height = " + num(p.ball.search_height) +
           ": must be >= ball_servo/approach_height (" + num(p.ball.approach_height) + ")";
  if (!(p.ibvs.ratio_test > 0.0 && p.ibvs.ratio_test <= 1.0))
    return "ibvs/ratio_test = " + num(p.ibvs.ratio_test) + ": must be in (0, 1]";
  if (p.ibvs.outlier_check != "pnp" && p.ibvs.outlier_check != "fundamental")
    return "ibvs/outlier_check = '" + p.ibvs.outlier_check + "': must be 'pnp' or 'fundamental'";
  if (!(p.ibvs.inlier_reprojection_px > 0.0) || !std::isfinite(p.ibvs.inlier_reprojection_px))
    return "ibvs/inlier_reprojection_px = " + num(p.ibvs.inlier_reprojection_px) + ": must be > 0";
  if (p.ibvs.image_scale > 1.0)
    return "ibvs/image_scale = " + num(p.ibvs.image_scale) + ": must be in (0, 1]";
  if (p.ibvs.min_features < 3)
    return "ibvs/min_features = " + std::to_string(p.ibvs.min_features) + ": must be >= 3";
  if (p.ibvs.max_features < p.ibvs.min_features)
    return "ibvs/max_features = " + std::to_string(p.ibvs.max_features) +
           ": must be >= ibvs/min_features";
  if (p.ibvs.sift_features < 0)
    return "ibvs/sift_features = " + std::to_string(p.ibvs.sift_features) + ": must be >= 0";
  return validateTracking(p.tracking, static_cast<int>(p.tracking.position_gain.size()));
}

std::string jointStateToChainOrder(const std::vector<std::string>& names,
                                   const std::vector<double>& positions,
                                   const std::vector<std::string>& chain_names,
                                   Eigen::VectorXd* q) {
  if (names.size() != positions.size())
    return std::to_string(names.size()) + " names but " + std::to_string(positions.size()) +
           " positions";
  q->resize(chain_names.size());
  for (size_t j = 0; j < chain_names.size(); ++j) {
    size_t i = 0;
    while (i < names.size() && names[i] != chain_names[j]) ++i;
    if (i == names.size()) return "joint '" + chain_names[j] + "' missing";
    if (!std::isfinite(positions[i])) return "joint '" + chain_names[j] + "' position not finite";
    (*q)[j] = positions[i];
  }
  return "";
}

}  // namespace obs_controllers
