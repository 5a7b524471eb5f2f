#include "online_behavior_selection/controllers/kinematics.h"

#include <fstream>
#include <sstream>

#include <urdf_parser/urdf_parser.h>
#include <kdl/frames.hpp>
#include <kdl/tree.hpp>
#include <kdl_parser/kdl_parser.hpp>

namespace obs_controllers {
namespace {

Eigen::Isometry3d toEigen(const KDL::Frame& f) {
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) out.linear()(r, c) = f.M(r, c);
    out.translation()(r) = f.p(r);
  }
  return out;
}

std::vector<std::string> movableJointNames(const KDL::Chain& chain) {
  std::vector<std::string> names;
  for (const auto& seg : chain.segments) {
    if (seg.getJoint().getType() != KDL::Joint::None) names.push_back(seg.getJoint().getName());
  }
  return names;
}

}  // namespace

std::unique_ptr<ArmKinematics> ArmKinematics::fromUrdfString(const std::string& urdf_xml,
                                                             const KinematicsFrames& frames,
                                                             std::string* error) {
  return build(urdf_xml, frames, error);
}

std::unique_ptr<ArmKinematics> ArmKinematics::fromUrdfFile(const std::string& path,
                                                           const KinematicsFrames& frames,
                                                           std::string* error) {
  std::ifstream in(path);
  if (!in) {
    *error = "cannot read URDF file " + path;
    return nullptr;
  }
  std::stringstream text;
  text << in.rdbuf();
  auto kin = build(text.str(), frames, error);
  if (!kin) *error = path + ": " + *error;
  return kin;
}

std::unique_ptr<ArmKinematics> ArmKinematics::build(const std::string& urdf_xml,
                                                    const KinematicsFrames& frames,
                                                    std::string* error) {
  urdf::ModelInterfaceSharedPtr model = urdf::parseURDF(urdf_xml);
  if (!model) {
    *error = "URDF does not parse";
    return nullptr;
  }
  KDL::Tree tree;
  if (!kdl_parser::treeFromUrdfModel(*model, tree)) {
    *error = "kdl_parser cannot build a tree from the URDF";
    return nullptr;
  }
  KDL::Chain tool_chain, camera_chain;
  if (!tree.getChain(frames.base, frames.tool, tool_chain)) {
    *error = "no kinematic chain from link '" + frames.base + "' to '" + frames.tool + "'";
    return nullptr;
  }
  if (!tree.getChain(frames.base, frames.camera, camera_chain)) {
    *error = "no kinematic chain from link '" + frames.base + "' to '" + frames.camera + "'";
    return nullptr;
  }
  std::vector<std::string> names = movableJointNames(tool_chain);
  if (names != movableJointNames(camera_chain)) {
    *error = "tool and camera chains do not share the same joints";
    return nullptr;
  }
  JointLimits limits;
  const int n = static_cast<int>(names.size());
  limits.lower.resize(n);
  limits.upper.resize(n);
  limits.velocity.resize(n);
  for (int i = 0; i < n; ++i) {
    urdf::JointConstSharedPtr joint = model->getJoint(names[i]);
    if (!joint || !joint->limits || joint->type == urdf::Joint::CONTINUOUS) {
      *error = "joint '" + names[i] + "' has no <limit> (a revolute joint with limits is needed)";
      return nullptr;
    }
    limits.lower[i] = joint->limits->lower;
    limits.upper[i] = joint->limits->upper;
    limits.velocity[i] = joint->limits->velocity;
    if (!(limits.lower[i] < limits.upper[i]) || !(limits.velocity[i] > 0.0)) {
      *error = "joint '" + names[i] + "' has an empty range or no velocity limit";
      return nullptr;
    }
  }
  return std::unique_ptr<ArmKinematics>(
      new ArmKinematics(tool_chain, camera_chain, limits, names, frames));
}

ArmKinematics::ArmKinematics(KDL::Chain tool_chain, KDL::Chain camera_chain, JointLimits limits,
                             std::vector<std::string> joint_names, KinematicsFrames frames)
    : tool_chain_(std::move(tool_chain)),
      camera_chain_(std::move(camera_chain)),
      limits_(std::move(limits)),
      joint_names_(std::move(joint_names)),
      frames_(std::move(frames)) {
  tool_fk_ = std::make_unique<KDL::ChainFkSolverPos_recursive>(tool_chain_);
  camera_fk_ = std::make_unique<KDL::ChainFkSolverPos_recursive>(camera_chain_);
  tool_jac_ = std::make_unique<KDL::ChainJntToJacSolver>(tool_chain_);
  q_kdl_.resize(tool_chain_.getNrOfJoints());
  jac_kdl_.resize(tool_chain_.getNrOfJoints());
  jacobian_.setZero(6, tool_chain_.getNrOfJoints());
  // The mount is rigid, so the tool->camera transform is the same at any configuration.
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(dof());
  tool_to_camera_ = toolPose(zero).inverse() * cameraPose(zero);
}

ArmKinematics::ArmKinematics(const ArmKinematics& other)
    : ArmKinematics(other.tool_chain_, other.camera_chain_, other.limits_, other.joint_names_,
                    other.frames_) {}

void ArmKinematics::loadJoints(const Eigen::VectorXd& q) {
  for (int i = 0; i < dof(); ++i) q_kdl_(i) = q[i];
}

Eigen::Isometry3d ArmKinematics::toolPose(const Eigen::VectorXd& q) {
  loadJoints(q);
  KDL::Frame f;
  tool_fk_->JntToCart(q_kdl_, f);
  return toEigen(f);
}

Eigen::Isometry3d ArmKinematics::cameraPose(const Eigen::VectorXd& q) {
  loadJoints(q);
  KDL::Frame f;
  camera_fk_->JntToCart(q_kdl_, f);
  return toEigen(f);
}

const Matrix6Xd& ArmKinematics::toolJacobian(const Eigen::VectorXd& q) {
  loadJoints(q);
  tool_jac_->JntToJac(q_kdl_, jac_kdl_);  // reference point: tool origin, base-frame axes
  jacobian_ = jac_kdl_.data;
  return jacobian_;
}

}  // namespace obs_controllers
