// A plant model of the WAM on libbarrett's joint-velocity loop, the loop wam_node runs for a
// jnt_vel_cmd stream (Wam::trackReferenceSignal), for the controller gtests: per joint
//   tau_cmd = clamp(kp (qd_cmd - qd_f) + kd d/dt(qd_cmd - qd_f), +-torque_limit)
//   tau     = first-order low-pass of tau_cmd (jvController2, omega per joint)
//   qd_f    = first-order low-pass of the measured qd (the driver's joint velocity filter)
// with gravity compensated exactly (the loads below stand for its errors). The arm is the
// URDF's rigid-body chain (KDL joint-space inertia, hand included) plus the motors' reflected
// inertia on the diagonal and the URDF's joint damping; velocity-product terms are left out (the
// arm moves at a few cm/s).
// The gains are libbarrett's config/wam7w.conf as config/sim/world.yaml models them.
// Environment: a stiff surface (spring-damper along a normal, at the tool origin), a constant
// load in joint torques the FT sensor does not see, and a force on the tool (a push) that it
// does see. Integrated semi-implicitly at sub-steps of the 2 ms command period.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <memory>
#include <string>

#include <kdl/chain.hpp>
#include <kdl/chaindynparam.hpp>
#include <kdl/tree.hpp>
#include <kdl_parser/kdl_parser.hpp>

#include "test_helpers.h"

namespace obs_test {

struct VelocityLoopGains {
  // libbarrett config/wam7w.conf, joint_velocity_control / _filter (ki is 0 there)
  Eigen::Matrix<double, 7, 1> kp =
      (Eigen::Matrix<double, 7, 1>() << 42, 42, 18, 18, 3, 3, 3).finished();
  Eigen::Matrix<double, 7, 1> kd =
      (Eigen::Matrix<double, 7, 1>() << 0, 0, 0, 0, 0, 0, 0.1).finished();
  Eigen::Matrix<double, 7, 1> torque_limit =
      (Eigen::Matrix<double, 7, 1>() << 25, 20, 15, 15, 5, 5, 5).finished();
  Eigen::Matrix<double, 7, 1> torque_omega =
      (Eigen::Matrix<double, 7, 1>() << 180, 180, 56, 56, 10, 30, 3).finished();
  double velocity_omega = 180.0;  // rad/s
  // reflected motor inertia (kg m^2), config/sim/world.yaml robot.armature
  Eigen::Matrix<double, 7, 1> armature =
      (Eigen::Matrix<double, 7, 1>() << 0.20, 0.20, 0.08, 0.08, 0.01, 0.01, 0.004).finished();
  double joint_damping = 0.5;  // N m s/rad, the URDF's <dynamics damping> (the simulator's too)
  // The simulator's other servo (robot.stream_servo: position): the stream integrated into a
  // position reference, tracked with these gains (config/sim/world.yaml robot.kp, robot.kd)
  // plus the velocity feed-forward kd qd_cmd. Not what a WAM runs; for comparison.
  bool position_servo = false;
  Eigen::Matrix<double, 7, 1> position_kp =
      (Eigen::Matrix<double, 7, 1>() << 900, 2500, 600, 500, 50, 50, 8).finished();
  Eigen::Matrix<double, 7, 1> position_kd =
      (Eigen::Matrix<double, 7, 1>() << 10, 20, 5, 2, 0.5, 0.5, 0.05).finished();
};

// A spring-damper surface: the tool origin penetrating `depth` along -normal gets
// normal * (stiffness depth + damping depth rate), never pulling.
struct StiffSurface {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  // base frame, toward the robot
  double stiffness = 0.0;                             // N/m; 0: no surface
  double damping = 0.0;                               // N s/m
  Eigen::Vector3d force(const Eigen::Vector3d& p, const Eigen::Vector3d& v) const {
    if (!(stiffness > 0.0)) return Eigen::Vector3d::Zero();
    const double depth = (point - p).dot(normal);
    if (depth <= 0.0) return Eigen::Vector3d::Zero();
    const double f = std::max(0.0, stiffness * depth - damping * v.dot(normal));
    return f * normal;
  }
};

class VelocityLoopArm {
 public:
  VelocityLoopArm(const std::string& urdf_path, const Eigen::VectorXd& q0,
                  const VelocityLoopGains& gains = VelocityLoopGains())
      : gains_(gains), kin_(load(urdf_path)), q_(q0), q_ref_(q0) {
    KDL::Tree tree;
    EXPECT_TRUE(kdl_parser::treeFromFile(urdf_path, tree));
    const oc::KinematicsFrames frames;
    EXPECT_TRUE(tree.getChain(frames.base, frames.tool, chain_));
    dynamics_ = std::make_unique<KDL::ChainDynParam>(chain_, KDL::Vector::Zero());
    qd_ = qd_f_ = tau_ = Eigen::VectorXd::Zero(7);
    error_ = Eigen::VectorXd::Zero(7);
  }

  // Advances one command period with the joint velocities commanded (held over it). Forces in
  // base axes at the tool origin; load: joint torques (unseen by the FT sensor).
  void step(const Eigen::VectorXd& qd_cmd, double period, const Eigen::Vector3d& push,
            const Eigen::VectorXd& load) {
    const int substeps = 8;
    const double h = period / substeps;
    for (int s = 0; s < substeps; ++s) {
      if (gains_.position_servo) {
        q_ref_ += h * qd_cmd;
        tau_ = gains_.position_kp.cwiseProduct(q_ref_ - q_) +
               gains_.position_kd.cwiseProduct(qd_cmd - qd_);
      } else {
        velocityLoop(qd_cmd, h);
      }
      const Eigen::Isometry3d tool = kin_->toolPose(q_);

      const oc::Matrix6Xd& J = kin_->toolJacobian(q_);
      const Eigen::Vector3d v = (J * qd_).head<3>();
      contact_ = surface.force(tool.translation(), v);
      oc::Vector6d external = oc::Vector6d::Zero();
      external.head<3>() = contact_ + push;
      const Eigen::VectorXd generalized =
          tau_ + J.transpose() * external + load - gains_.joint_damping * qd_;
      const Eigen::MatrixXd M = mass();
      qd_ += h * M.ldlt().solve(generalized);
      q_ += h * qd_;
    }
    time_ += period;
  }

  // The wrench the FT sensor reports (environment on the tool, tool frame, at the tool origin):
  // the surface's force and the push, not the unmodelled load.
  oc::Vector6d wrench(const Eigen::Vector3d& push) {
    const Eigen::Isometry3d tool = kin_->toolPose(q_);
    oc::Vector6d w = oc::Vector6d::Zero();
    w.head<3>() = tool.linear().transpose() * (contact_ + push);
    return w;
  }

  const Eigen::VectorXd& q() const { return q_; }
  const Eigen::VectorXd& qd() const { return qd_; }
  Eigen::Isometry3d toolPose() { return kin_->toolPose(q_); }
  // Tool origin velocity (base frame) and the commanded one for given joint velocities.
  Eigen::Vector3d toolVelocity() { return (kin_->toolJacobian(q_) * qd_).head<3>(); }
  Eigen::Vector3d toolVelocityOf(const Eigen::VectorXd& qd) {
    return (kin_->toolJacobian(q_) * qd).head<3>();
  }
  // Joint torques of a force at the tool origin (base axes), e.g. to make an unmodelled load.
  Eigen::VectorXd torquesOf(const Eigen::Vector3d& force) {
    oc::Vector6d w = oc::Vector6d::Zero();
    w.head<3>() = force;
    return kin_->toolJacobian(q_).transpose() * w;
  }
  Eigen::MatrixXd mass() {
    KDL::JntArray q(7);
    for (int i = 0; i < 7; ++i) q(i) = q_[i];
    KDL::JntSpaceInertiaMatrix H(7);
    dynamics_->JntToMass(q, H);
    Eigen::MatrixXd M = H.data;
    M.diagonal() += gains_.armature;
    return M;
  }
  double time() const { return time_; }

  StiffSurface surface;

 private:
  void velocityLoop(const Eigen::VectorXd& qd_cmd, double h) {
    qd_f_ += gains_.velocity_omega * h * (qd_ - qd_f_);
    const Eigen::VectorXd error = qd_cmd - qd_f_;
    const Eigen::VectorXd rate = (error - error_) / h;
    error_ = error;
    Eigen::VectorXd command = gains_.kp.cwiseProduct(error) + gains_.kd.cwiseProduct(rate);
    command = command.cwiseMax(-gains_.torque_limit).cwiseMin(gains_.torque_limit);
    tau_ += (gains_.torque_omega * h).cwiseProduct(command - tau_);
  }

  static std::unique_ptr<oc::ArmKinematics> load(const std::string& path) {
    std::string error;
    auto kin = oc::ArmKinematics::fromUrdfFile(path, oc::KinematicsFrames(), &error);
    EXPECT_TRUE(kin) << error;
    return kin;
  }

  VelocityLoopGains gains_;
  std::unique_ptr<oc::ArmKinematics> kin_;
  KDL::Chain chain_;
  std::unique_ptr<KDL::ChainDynParam> dynamics_;
  Eigen::VectorXd q_, q_ref_, qd_, qd_f_, tau_, error_;
  Eigen::Vector3d contact_ = Eigen::Vector3d::Zero();
  double time_ = 0.0;
};

}  // namespace obs_test
