// Helpers of the controllers that move the tool (impedance, ball servo).
#pragma once

#include <string>
#include <vector>

#include "online_behavior_selection/controllers/types.h"

namespace obs_controllers {

// Rotation vector (axis * angle) of R.
Eigen::Vector3d rotationVector(const Eigen::Matrix3d& R);

// Base-frame centres of the usable detections: 3-D from the detector, else from the apparent
// radius of a ball of ball_radius (needs the camera intrinsics); others are skipped.
std::vector<Eigen::Vector3d> ballCentresInBase(const RobotState& state,
                                               const BallDetectionSet& balls,
                                               const CameraIntrinsics* camera, double ball_radius);

// A tool-frame twist [v; w] with base-frame axes (R: tool orientation in base).
Vector6d toBaseAxes(const Eigen::Matrix3d& R, const Vector6d& tool_twist);

// The checks shared by the commands that move the tool (IMPEDANCE, BALL_SERVO): speed, motion
// direction (a unit vector if unit_direction and speed > 0), offsets, wrench and stiffness.
std::string checkMotionCommand(const CommandSpec& cmd, bool unit_direction);

}  // namespace obs_controllers
