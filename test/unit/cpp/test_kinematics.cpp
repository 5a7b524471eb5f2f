// FK against an independent standard-DH computation (DESIGN.md section 3), Jacobian against
// finite differences, and the limits read from the URDF.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "online_behavior_selection/controllers/kinematics.h"

using obs_controllers::ArmKinematics;
using obs_controllers::KinematicsFrames;

namespace {

// libbarrett wam7w.conf, T_i = Rz(theta) Tz(d) Tx(a) Rx(alpha); (alpha, a, d).
const double kDh[7][3] = {{-M_PI / 2, 0, 0},     {M_PI / 2, 0, 0},    {-M_PI / 2, 0.045, 0.55},
                          {M_PI / 2, -0.045, 0}, {-M_PI / 2, 0, 0.3}, {M_PI / 2, 0, 0},
                          {0, 0, 0.0609}};

Eigen::Isometry3d dhForward(const Eigen::VectorXd& q) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  for (int i = 0; i < 7; ++i) {
    T = T * Eigen::AngleAxisd(q[i], Eigen::Vector3d::UnitZ()) *
        Eigen::Translation3d(kDh[i][1], 0, kDh[i][2]) *
        Eigen::AngleAxisd(kDh[i][0], Eigen::Vector3d::UnitX());
  }
  return T;
}

std::unique_ptr<ArmKinematics> load(const KinematicsFrames& frames = KinematicsFrames()) {
  std::string error;
  auto kin = ArmKinematics::fromUrdfFile(OBS_URDF_PATH, frames, &error);
  EXPECT_TRUE(kin) << error;
  return kin;
}

Eigen::VectorXd randomConfiguration(ArmKinematics& kin, std::mt19937& rng) {
  Eigen::VectorXd q(kin.dof());
  for (int i = 0; i < kin.dof(); ++i) {
    std::uniform_real_distribution<double> u(kin.limits().lower[i], kin.limits().upper[i]);
    q[i] = u(rng);
  }
  return q;
}

}  // namespace

TEST(Kinematics, JointNamesAndLimitsComeFromTheUrdf) {
  auto kin = load();
  ASSERT_EQ(kin->dof(), 7);
  for (int i = 0; i < 7; ++i) EXPECT_EQ(kin->jointNames()[i], "wam_j" + std::to_string(i + 1));
  EXPECT_DOUBLE_EQ(kin->limits().lower[3], -0.9);
  EXPECT_DOUBLE_EQ(kin->limits().upper[3], 3.1);
  EXPECT_DOUBLE_EQ(kin->limits().lower[4], -4.76);
  EXPECT_DOUBLE_EQ(kin->limits().velocity[0], 1.5);
}

TEST(Kinematics, FlangeForwardKinematicsMatchesDhTableAtRandomConfigurations) {
  KinematicsFrames frames;
  frames.tool = "wam/flange";
  auto kin = load(frames);
  std::mt19937 rng(42);
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::VectorXd q = randomConfiguration(*kin, rng);
    const Eigen::Isometry3d expected = dhForward(q);
    const Eigen::Isometry3d got = kin->toolPose(q);
    // The URDF stores pi/2 to 10 digits, hence 1e-7 and not machine precision.
    EXPECT_LT((got.translation() - expected.translation()).norm(), 1e-7) << "trial " << trial;
    EXPECT_LT((got.linear() - expected.linear()).norm(), 1e-7) << "trial " << trial;
  }
}

TEST(Kinematics, ZeroConfigurationIsTheStretchedArmPointingUp) {
  KinematicsFrames frames;
  frames.tool = "wam/flange";
  auto kin = load(frames);
  const Eigen::Isometry3d T = kin->toolPose(Eigen::VectorXd::Zero(7));
  // 0.55 upper arm + 0.30 forearm + 0.0609 wrist; the +-0.045 elbow offsets cancel.
  EXPECT_LT((T.translation() - Eigen::Vector3d(0, 0, 0.9109)).norm(), 1e-7);
  EXPECT_LT((T.linear() - Eigen::Matrix3d::Identity()).norm(), 1e-7);
}

TEST(Kinematics, ToolIsAPureApproachOffsetOfTheFlangeAndCameraAxesFollowTheContract) {
  KinematicsFrames flange_frames;
  flange_frames.tool = "wam/flange";
  auto flange = load(flange_frames);
  auto kin = load();
  std::mt19937 rng(7);
  const Eigen::VectorXd q = randomConfiguration(*kin, rng);
  const Eigen::Isometry3d flange_to_tool = flange->toolPose(q).inverse() * kin->toolPose(q);
  EXPECT_LT((flange_to_tool.linear() - Eigen::Matrix3d::Identity()).norm(), 1e-7);
  EXPECT_NEAR(flange_to_tool.translation().head<2>().norm(), 0.0, 1e-7);
  EXPECT_GT(flange_to_tool.translation().z(), 0.0);
  // doc/interfaces.md: optical z = tool z, optical y = tool x, optical x = -tool y.
  const Eigen::Matrix3d R = kin->toolToCamera().linear();
  EXPECT_LT((R.col(2) - Eigen::Vector3d::UnitZ()).norm(), 1e-7);
  EXPECT_LT((R.col(1) - Eigen::Vector3d::UnitX()).norm(), 1e-7);
  EXPECT_LT((R.col(0) + Eigen::Vector3d::UnitY()).norm(), 1e-7);
  const Eigen::Isometry3d camera = kin->cameraPose(q);
  EXPECT_LT((camera.matrix() - (kin->toolPose(q) * kin->toolToCamera()).matrix()).norm(), 1e-7);
}

TEST(Kinematics, JacobianMatchesFiniteDifferences) {
  auto kin = load();
  std::mt19937 rng(3);
  const double h = 1e-6;
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::VectorXd q = randomConfiguration(*kin, rng);
    const obs_controllers::Matrix6Xd J = kin->toolJacobian(q);
    const Eigen::Isometry3d T0 = kin->toolPose(q);
    for (int j = 0; j < 7; ++j) {
      Eigen::VectorXd qp = q;
      qp[j] += h;
      const Eigen::Isometry3d T1 = kin->toolPose(qp);
      const Eigen::Vector3d v = (T1.translation() - T0.translation()) / h;
      const Eigen::AngleAxisd dR(T1.linear() * T0.linear().transpose());
      const Eigen::Vector3d w = dR.axis() * dR.angle() / h;
      EXPECT_LT((J.col(j).head<3>() - v).norm(), 1e-5) << "trial " << trial << " joint " << j;
      EXPECT_LT((J.col(j).tail<3>() - w).norm(), 1e-5) << "trial " << trial << " joint " << j;
    }
  }
}

TEST(Kinematics, RefusesMissingFramesAndBadFiles) {
  std::string error;
  KinematicsFrames frames;
  frames.tool = "no_such_link";
  EXPECT_FALSE(ArmKinematics::fromUrdfFile(OBS_URDF_PATH, frames, &error));
  EXPECT_NE(error.find("no_such_link"), std::string::npos) << error;
  EXPECT_FALSE(ArmKinematics::fromUrdfString("<robot>", KinematicsFrames(), &error));
  EXPECT_FALSE(ArmKinematics::fromUrdfFile("/nonexistent.urdf", KinematicsFrames(), &error));
  EXPECT_NE(error.find("/nonexistent.urdf"), std::string::npos) << error;
}
