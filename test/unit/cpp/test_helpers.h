// Shared helpers of the controller gtests: the URDF kinematics, command builders, a kinematic
// arm simulation (integrates the commanded joint velocities).
#pragma once

#include <gtest/gtest.h>

#include <memory>
#include <string>

#include "online_behavior_selection/controllers/ball_servo_controller.h"
#include "online_behavior_selection/controllers/controller_core.h"
#include "online_behavior_selection/controllers/impedance_controller.h"

namespace obs_test {

namespace oc = obs_controllers;

inline std::unique_ptr<oc::ArmKinematics> loadKinematics() {
  std::string error;
  auto kin = oc::ArmKinematics::fromUrdfFile(OBS_URDF_PATH, oc::KinematicsFrames(), &error);
  EXPECT_TRUE(kin) << error;
  return kin;
}

// A well-conditioned configuration with the tool pointing forward-down, away from limits.
inline Eigen::VectorXd workingConfiguration() {
  Eigen::VectorXd q(7);
  q << 0.0, 0.6, 0.0, 1.9, 0.0, -0.9, 0.0;
  return q;
}

inline oc::CommandSpec impedanceCommand(uint32_t sequence, const Eigen::Vector3d& direction,
                                        double speed) {
  oc::CommandSpec c;
  c.sequence = sequence;
  c.state = "test";
  c.controller = "impedance_" + std::to_string(sequence);
  c.type = oc::kImpedance;
  c.motion_direction = direction;
  c.speed = speed;
  return c;
}

// Fresh inputs at time `now` for a core that reads q, the wrench and the command.
struct Inputs {
  Eigen::VectorXd q;
  oc::Vector6d wrench = oc::Vector6d::Zero();
  oc::CommandSpec command;
  bool have_command = false;
  oc::TickInputs at(double now) {
    oc::TickInputs in;
    in.now = now;
    in.q = &q;
    in.joint_time = now;
    in.wrench = &wrench;
    in.wrench_time = now;
    if (have_command) in.command = &command, in.command_time = now;
    return in;
  }
};

}  // namespace obs_test
