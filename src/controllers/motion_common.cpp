#include "online_behavior_selection/controllers/motion_common.h"

#include <cmath>

namespace obs_controllers {

Eigen::Vector3d rotationVector(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.axis() * aa.angle();
}

std::vector<Eigen::Vector3d> ballCentresInBase(const RobotState& state,
                                               const BallDetectionSet& balls,
                                               const CameraIntrinsics* camera, double ball_radius) {
  std::vector<Eigen::Vector3d> out;
  for (const auto& ball : balls.balls) {
    Eigen::Vector3d p_cam = ball.p_camera;
    if (!p_cam.allFinite() || p_cam.z() <= 0.0) {
      if (!camera || !camera->valid() || !(ball.radius_px > 0.0)) continue;
      // Apparent radius -> depth of a ball of known size (pinhole).
      const double z = camera->fx * ball_radius / ball.radius_px;
      p_cam = Eigen::Vector3d((ball.u - camera->cx) / camera->fx * z,
                              (ball.v - camera->cy) / camera->fy * z, z);
    }
    out.push_back(state.camera * p_cam);
  }
  return out;
}

Vector6d toBaseAxes(const Eigen::Matrix3d& R, const Vector6d& tool_twist) {
  Vector6d out;
  out.head<3>() = R * tool_twist.head<3>();
  out.tail<3>() = R * tool_twist.tail<3>();
  return out;
}

std::string checkMotionCommand(const CommandSpec& cmd, bool unit_direction) {
  if (!std::isfinite(cmd.speed) || cmd.speed < 0.0)
    return "speed " + formatNumber(cmd.speed) + " is not a finite value >= 0";
  if (!cmd.motion_direction.allFinite()) return "motion_direction has NaN/inf";
  if (!cmd.target_offset.allFinite()) return "target_offset has NaN/inf";
  if (!std::isfinite(cmd.motion_delay) || cmd.motion_delay < 0.0)
    return "motion_delay " + formatNumber(cmd.motion_delay) + " is not a finite value >= 0";
  if (unit_direction && cmd.speed > 0.0 && std::abs(cmd.motion_direction.norm() - 1.0) > 1e-3)
    return "motion_direction is not a unit vector (norm " +
           formatNumber(cmd.motion_direction.norm()) + ")";
  if (!cmd.desired_wrench.allFinite()) return "desired_wrench has NaN/inf";
  if (!cmd.stiffness.allFinite() || (cmd.stiffness.array() < 0.0).any())
    return "stiffness has NaN/inf or a negative entry";
  return "";
}

}  // namespace obs_controllers
