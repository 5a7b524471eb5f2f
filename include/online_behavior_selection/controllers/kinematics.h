// WAM arm kinematics from the URDF through kdl_parser + KDL: tool and camera forward kinematics,
// the tool Jacobian and the joint limits. Pure core: no ROS.
#pragma once

#include <Eigen/Geometry>
#include <memory>
#include <string>
#include <vector>

#include <kdl/chain.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <kdl/jacobian.hpp>
#include <kdl/jntarray.hpp>

#include "online_behavior_selection/controllers/controller_parameter_table.h"

namespace obs_controllers {

using Matrix6Xd = Eigen::Matrix<double, 6, Eigen::Dynamic>;
using Vector6d = Eigen::Matrix<double, 6, 1>;

struct KinematicsFrames {
  std::string base = parameters::defaults::base_frame;
  std::string tool = parameters::defaults::tool_frame;
  std::string camera = parameters::defaults::camera_frame;
};

// Joint limits of the chain's movable joints, in chain order (from the URDF <limit> tags).
struct JointLimits {
  Eigen::VectorXd lower, upper, velocity;
};

// Not thread-safe (KDL solvers keep scratch state): give every thread its own copy.
class ArmKinematics {
 public:
  // Builds from URDF text; returns nullptr and sets *error (one line) on failure.
  static std::unique_ptr<ArmKinematics> fromUrdfString(const std::string& urdf_xml,
                                                       const KinematicsFrames& frames,
                                                       std::string* error);
  static std::unique_ptr<ArmKinematics> fromUrdfFile(const std::string& path,
                                                     const KinematicsFrames& frames,
                                                     std::string* error);
  ArmKinematics(const ArmKinematics& other);

  int dof() const { return static_cast<int>(joint_names_.size()); }
  const std::vector<std::string>& jointNames() const { return joint_names_; }
  const JointLimits& limits() const { return limits_; }
  const KinematicsFrames& frames() const { return frames_; }

  // Pose of the tool / camera frame in the base frame.
  Eigen::Isometry3d toolPose(const Eigen::VectorXd& q);
  Eigen::Isometry3d cameraPose(const Eigen::VectorXd& q);
  // Constant mount transform: the camera frame expressed in the tool frame.
  const Eigen::Isometry3d& toolToCamera() const { return tool_to_camera_; }
  // Geometric Jacobian of the tool origin, base-frame axes: [v; w] = J qdot.
  const Matrix6Xd& toolJacobian(const Eigen::VectorXd& q);

 private:
  ArmKinematics(KDL::Chain tool_chain, KDL::Chain camera_chain, JointLimits limits,
                std::vector<std::string> joint_names, KinematicsFrames frames);
  static std::unique_ptr<ArmKinematics> build(const std::string& urdf_xml,
                                              const KinematicsFrames& frames, std::string* error);
  void loadJoints(const Eigen::VectorXd& q);

  KDL::Chain tool_chain_, camera_chain_;
  JointLimits limits_;
  std::vector<std::string> joint_names_;
  KinematicsFrames frames_;
  Eigen::Isometry3d tool_to_camera_;
  std::unique_ptr<KDL::ChainFkSolverPos_recursive> tool_fk_, camera_fk_;
  std::unique_ptr<KDL::ChainJntToJacSolver> tool_jac_;
  KDL::JntArray q_kdl_;
  KDL::Jacobian jac_kdl_;
  Matrix6Xd jacobian_;
};

}  // namespace obs_controllers
