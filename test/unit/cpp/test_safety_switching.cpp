// Safety limits (speed cap, joint velocity limits, joint-limit margin), the switching rule,
// refusal of bad commands and holding on stale inputs.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include <Eigen/SVD>

#include "test_helpers.h"

using namespace obs_test;

namespace {

oc::SafetyParams safetyParams() {
  oc::SafetyParams p;
  p.max_joint_velocity = 0.5;
  p.max_linear_speed = 0.1;
  p.max_angular_speed = 0.4;
  p.joint_limit_margin = 0.05;
  return p;
}

}  // namespace

TEST(Safety, HugeTwistIsCappedAndJointVelocitiesStayWithinLimits) {
  auto kin = loadKinematics();
  const oc::SafetyLimiter safety(kin->limits(), safetyParams());
  const Eigen::VectorXd q = workingConfiguration();
  oc::Vector6d twist;
  twist << 3.0, -2.0, 1.0, 0.0, 0.0, 0.0;  // 3.7 m/s asked
  oc::SaturationFlags flags;
  const Eigen::VectorXd qdot = safety.toJointVelocities(q, kin->toolJacobian(q), twist, &flags);
  EXPECT_TRUE(flags.cartesian);
  EXPECT_TRUE(flags.any());
  const oc::Vector6d achieved = kin->toolJacobian(q) * qdot;
  EXPECT_LE(achieved.head<3>().norm(), 0.1 + 1e-6);
  EXPECT_GT(achieved.head<3>().norm(), 0.09);  // capped, not zeroed
  // direction preserved
  EXPECT_GT(achieved.head<3>().normalized().dot(twist.head<3>().normalized()), 0.99);
  for (int i = 0; i < 7; ++i) EXPECT_LE(std::abs(qdot[i]), 0.5 + 1e-12);
}

TEST(Safety, JointVelocityScalingKeepsTheDirection) {
  auto kin = loadKinematics();
  const oc::SafetyLimiter safety(kin->limits(), safetyParams());
  Eigen::VectorXd qdot(7);
  qdot << 2.0, -1.0, 0.5, 0.0, 0.1, 0.0, 0.0;
  oc::SaturationFlags flags;
  const Eigen::VectorXd out = safety.limitJoints(workingConfiguration(), qdot, &flags);
  EXPECT_TRUE(flags.joint_velocity);
  EXPECT_NEAR(out[0], 0.5, 1e-12);
  EXPECT_NEAR((out / out.norm() - qdot / qdot.norm()).norm(), 0.0, 1e-12);
}

TEST(Safety, JointInsideItsMarginMovesBackOutAndMayLeaveFaster) {
  auto kin = loadKinematics();
  const oc::SafetyParams params = safetyParams();
  const oc::SafetyLimiter safety(kin->limits(), params);
  Eigen::VectorXd q = workingConfiguration();
  q[1] = kin->limits().upper[1] - 0.03;  // inside the 0.05 rad margin
  Eigen::VectorXd toward = Eigen::VectorXd::Zero(7), away = Eigen::VectorXd::Zero(7);
  toward[1] = 0.3;
  away[1] = -0.3;
  oc::SaturationFlags flags;
  // 0.02 rad deep in the margin: not further, and back out at the recovery gain times the depth
  EXPECT_NEAR(safety.limitJoints(q, toward, &flags)[1], -params.joint_limit_recovery_gain * 0.02,
              1e-9);
  EXPECT_TRUE(flags.joint_limit);
  oc::SaturationFlags flags_away;
  EXPECT_DOUBLE_EQ(safety.limitJoints(q, away, &flags_away)[1], -0.3);
  EXPECT_FALSE(flags_away.any());
  // In the slow-down band (margin .. 2 margin) the speed toward the limit ramps down.
  q[1] = kin->limits().upper[1] - 0.075;
  oc::SaturationFlags flags_band;
  EXPECT_NEAR(safety.limitJoints(q, toward, &flags_band)[1], 0.5 * 0.5, 1e-9);
}

TEST(Safety, JointLimitMarginHoldsInAClosedLoopPushingIntoTheLimit) {
  auto kin = loadKinematics();
  const oc::SafetyLimiter safety(kin->limits(), safetyParams());
  Eigen::VectorXd q = workingConfiguration();
  const double dt = 0.002;
  for (int k = 0; k < 5000; ++k) {
    oc::SaturationFlags flags;
    Eigen::VectorXd qdot = Eigen::VectorXd::Constant(7, 0.5);
    q += safety.limitJoints(q, qdot, &flags) * dt;
  }
  for (int i = 0; i < 7; ++i) EXPECT_LE(q[i], kin->limits().upper[i] - 0.05 + 1e-9) << i;
}

TEST(Safety, AJointALoadDeflectsIntoTheMarginIsBroughtBackOut) {
  // The driver's servo tracks a reference; a load that grows after the command has stopped the
  // joint at its margin (pulling the drawer harder on the soft wrist joint 6) deflects the joint
  // 0.03 rad past the reference, into the margin. Without recovery it stays 0.03 rad inside;
  // with it, the reference backs off until the joint is at the margin again.
  auto kin = loadKinematics();
  for (const double gain : {0.0, 2.0, 6.0}) {
    oc::SafetyParams p = safetyParams();
    p.joint_limit_recovery_gain = gain;
    const oc::SafetyLimiter safety(kin->limits(), p);
    Eigen::VectorXd reference = workingConfiguration();
    reference[5] = kin->limits().upper[5] - 0.15;
    Eigen::VectorXd q = reference;
    for (int k = 0; k < 5000; ++k) {  // 10 s commanding joint 6 toward its upper limit
      const double t = k * 0.002;
      const double deflection = 0.03 * std::clamp((t - 2.0) / 2.0, 0.0, 1.0);
      q = reference;
      q[5] += deflection;
      Eigen::VectorXd qdot = Eigen::VectorXd::Zero(7);
      qdot[5] = 0.3;
      oc::SaturationFlags flags;
      reference += safety.limitJoints(q, qdot, &flags) * 0.002;
    }
    const double room = kin->limits().upper[5] - q[5];
    if (gain > 0.0)
      EXPECT_NEAR(room, p.joint_limit_margin, 2e-3);
    else
      EXPECT_NEAR(room, p.joint_limit_margin - 0.03, 2e-3);
  }
}

TEST(Safety, LimitAvoidanceTakesJointsOutOfTheBandWithoutMovingTheTool) {
  // Seed 3 of the ball task with the constant lambda, 8 s in: J1 and J3 wound up to 0.05 and 0.09
  // rad from their limits in opposite directions. Asked for no tool motion, the null-space term
  // turns them back out of the band while the tool stays put; switched off, nothing moves.
  auto kin = loadKinematics();
  Eigen::VectorXd start(7);
  start << -2.55, -0.17, 2.71, 2.44, 0.33, -0.11, -0.14;
  for (const double band : {0.0, 0.4}) {
    oc::SafetyParams p = safetyParams();
    p.limit_avoidance_band = band;
    const oc::SafetyLimiter safety(kin->limits(), p);
    Eigen::VectorXd q = start;
    for (int k = 0; k < 5000; ++k) {  // 10 s
      oc::SaturationFlags flags;
      q += safety.toJointVelocities(q, kin->toolJacobian(q), oc::Vector6d::Zero(), &flags) * 0.002;
    }
    const Eigen::Isometry3d before = kin->toolPose(start), after = kin->toolPose(q);
    EXPECT_LT((after.translation() - before.translation()).norm(), 0.01) << band;
    EXPECT_LT(Eigen::AngleAxisd(after.linear().transpose() * before.linear()).angle(), 0.02)
        << band;
    if (band == 0.0) {
      EXPECT_LT((q - start).norm(), 1e-9);
    } else {
      EXPECT_GT(q[0] - kin->limits().lower[0], 0.2);  // J1 well out of its margin
      EXPECT_GT(kin->limits().upper[2] - q[2], 0.2);  // J3 too
    }
  }
}

TEST(Safety, LimitAvoidanceKeepsTheTwist) {
  // J1 near its lower limit: with the avoidance the same twist comes with J1 moving less toward
  // the limit (or away from it).
  auto kin = loadKinematics();
  Eigen::VectorXd q(7);
  q << -2.35, -0.17, 2.55, 2.44, 0.33, -0.11, -0.14;  // J1, J3 0.25 rad inside the band
  oc::Vector6d twist;
  twist << 0.03, -0.02, 0.01, 0.0, 0.05, 0.0;
  oc::SafetyParams constant = safetyParams();
  // J2 = -0.17 is inside the adaptive damping's region, which trades some twist for less J1/J3
  // spin; the subject here is the avoidance, so both runs use the constant lambda.
  constant.dls_singular_region = 0.0;
  oc::SafetyParams off = constant;
  off.limit_avoidance_band = 0.0;
  double j1[2];
  int i = 0;
  for (const oc::SafetyParams& p : {off, constant}) {
    const oc::SafetyLimiter safety(kin->limits(), p);
    oc::SaturationFlags flags;
    const Eigen::VectorXd qdot = safety.toJointVelocities(q, kin->toolJacobian(q), twist, &flags);
    EXPECT_LT((kin->toolJacobian(q) * qdot - twist).norm(), 2e-3);  // the DLS's own error
    j1[i++] = qdot[0];
  }
  EXPECT_GT(j1[1], j1[0] + 0.01);
}

TEST(Safety, WithResolveAJointAtItsLimitIsTakenOutAndTheOthersKeepTheTwist) {
  // J1 at its lower margin, J3 near its upper limit (ball seed 3 with the constant lambda, 8 s in).
  // The twist wants J1 further down; clamped alone, the tool missed the twist by 0.10 (m/s, rad/s).
  auto kin = loadKinematics();
  Eigen::VectorXd q(7);
  q << -2.55, -0.17, 2.71, 2.44, 0.33, -0.11, -0.14;
  oc::Vector6d twist;
  twist << 0.03, -0.02, 0.01, 0.0, 0.05, 0.0;
  oc::SafetyParams p = safetyParams();
  p.dls_singular_region = 0.0;  // the re-solve was made for the constant lambda
  p.resolve_clamped_joints = true;
  const oc::SafetyLimiter safety(kin->limits(), p);
  oc::SaturationFlags flags;
  const Eigen::VectorXd qdot = safety.toJointVelocities(q, kin->toolJacobian(q), twist, &flags);
  EXPECT_GE(qdot[0], -1e-9);  // not toward the limit
  EXPECT_LT((kin->toolJacobian(q) * qdot - twist).norm(), 5e-3);
  // off (as shipped): J1 is clamped and the twist missed
  p.resolve_clamped_joints = false;
  const oc::SafetyLimiter clamping(kin->limits(), p);
  const Eigen::VectorXd clamped =
      clamping.toJointVelocities(q, kin->toolJacobian(q), twist, &flags);
  EXPECT_GT((kin->toolJacobian(q) * clamped - twist).norm(), 0.05);
}

TEST(Safety, AdaptiveDampingGrowsOnlyInsideTheSingularRegion) {
  auto kin = loadKinematics();
  oc::SafetyParams p = safetyParams();
  p.dls_damping = 0.02;
  p.dls_singular_region = 0.0;  // off
  const oc::SafetyLimiter constant(kin->limits(), p);
  EXPECT_DOUBLE_EQ(constant.dampingSquared(0.0), 0.02 * 0.02);  // off: lambda only
  p.dls_singular_region = 0.1;
  p.dls_damping_max = 0.2;
  const oc::SafetyLimiter adaptive(kin->limits(), p);
  EXPECT_DOUBLE_EQ(adaptive.dampingSquared(0.1 * 0.1), 0.02 * 0.02);  // at the region's edge
  EXPECT_DOUBLE_EQ(adaptive.dampingSquared(0.5 * 0.5), 0.02 * 0.02);  // outside
  EXPECT_NEAR(adaptive.dampingSquared(0.0), 0.02 * 0.02 + 0.2 * 0.2, 1e-15);  // singular
  EXPECT_NEAR(adaptive.dampingSquared(0.05 * 0.05), 0.02 * 0.02 + 0.75 * 0.2 * 0.2, 1e-15);
}

TEST(Safety, NearTheJ1J3AlignmentAdaptiveDampingStopsTheSpinButKeepsTheRest) {
  // Ball seed 1, 3 s in (bag, constant lambda): J2 = -0.11, so J1 and J3 are nearly aligned and the
  // smallest singular value of J is 0.03. With the constant lambda the DLS turned J1 and J3
  // against each other at the cap for 4 s.
  auto kin = loadKinematics();
  Eigen::VectorXd q(7);
  q << 1.19, -0.11, -1.42, 2.70, -0.71, -0.27, 0.46;
  const oc::Matrix6Xd jacobian = kin->toolJacobian(q);
  const Eigen::JacobiSVD<oc::Matrix6Xd> svd(jacobian, Eigen::ComputeThinU | Eigen::ComputeThinV);
  ASSERT_LT(svd.singularValues()[5], 0.05);
  oc::Vector6d twist;
  twist << 0.03, -0.02, 0.01, 0.10, 0.05, 0.0;
  oc::SafetyParams p = safetyParams();
  p.dls_singular_region = 0.0;  // constant lambda
  const Eigen::VectorXd plain =
      oc::SafetyLimiter(kin->limits(), p).dampedLeastSquares(jacobian, twist);
  p.dls_singular_region = 0.08;
  p.dls_damping_max = 0.1;
  const Eigen::VectorXd damped =
      oc::SafetyLimiter(kin->limits(), p).dampedLeastSquares(jacobian, twist);
  const Eigen::VectorXd weakest = svd.matrixV().col(5);
  // the motion along the weakest direction (which barely moves the tool) shrinks severalfold
  EXPECT_LT(std::abs(weakest.dot(damped)), 0.3 * std::abs(weakest.dot(plain)));
  EXPECT_LT(damped.norm(), plain.norm());
  // the twist along the well-conditioned directions (sigma > 0.3) is still made
  for (int k = 0; k < 4; ++k) {
    ASSERT_GT(svd.singularValues()[k], 0.3);
    const oc::Vector6d u = svd.matrixU().col(k);
    EXPECT_NEAR(u.dot(jacobian * damped), u.dot(twist), 0.1 * twist.norm()) << "direction " << k;
  }
}

TEST(Safety, NonFiniteTwistGivesZeros) {
  auto kin = loadKinematics();
  const oc::SafetyLimiter safety(kin->limits(), safetyParams());
  oc::Vector6d twist = oc::Vector6d::Zero();
  twist[2] = NAN;
  oc::SaturationFlags flags;
  const Eigen::VectorXd q = workingConfiguration();
  EXPECT_EQ(safety.toJointVelocities(q, kin->toolJacobian(q), twist, &flags).norm(), 0.0);
}

class CoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    kin_ = loadKinematics();
    // These tests compare single ticks with the controller laws; the acceleration ramp that
    // follows them has tests of its own (CoreRamp).
    params_.safety.max_joint_acceleration = 0.0;
    core_ = std::make_unique<oc::ControllerCore>(
        *kin_, params_, std::vector<std::shared_ptr<const oc::GoalView>>());
    in_.q = workingConfiguration();
  }
  oc::TickOutput send(const oc::CommandSpec& cmd, double now) {
    in_.command = cmd;
    in_.have_command = true;
    return core_->tick(in_.at(now));
  }
  oc::CoreParams params_;
  std::unique_ptr<oc::ArmKinematics> kin_;
  std::unique_ptr<oc::ControllerCore> core_;
  Inputs in_;
};

TEST_F(CoreTest, HoldsUntilTheFirstCommandThenRuns) {
  oc::TickOutput out = core_->tick(in_.at(0.0));
  EXPECT_TRUE(out.holding);
  EXPECT_EQ(out.qdot.norm(), 0.0);
  out = send(impedanceCommand(1, Eigen::Vector3d::UnitZ(), 0.05), 0.002);
  EXPECT_FALSE(out.holding) << out.hold_reason;
  EXPECT_TRUE(out.switched);
  EXPECT_EQ(out.type, oc::kImpedance);
  const oc::Vector6d twist = kin_->toolJacobian(in_.q) * out.qdot;
  const Eigen::Vector3d z_tool = kin_->toolPose(in_.q).linear().col(2);
  EXPECT_NEAR(twist.head<3>().dot(z_tool), 0.05, 2e-3);  // moves along tool z at speed
}

TEST_F(CoreTest, NewControllerStartsFreshAndNoTickMixesTwo) {
  // A runs and builds up an anchor error (the arm was moved); then C is selected.
  send(impedanceCommand(1, Eigen::Vector3d::UnitX(), 0.03), 0.0);
  in_.q[0] += 0.05;
  const oc::TickOutput with_a = core_->tick(in_.at(0.002));
  EXPECT_FALSE(with_a.holding);
  const oc::CommandSpec c = impedanceCommand(2, Eigen::Vector3d::UnitZ(), 0.02);
  const oc::TickOutput first_c = send(c, 0.004);
  EXPECT_TRUE(first_c.switched);
  EXPECT_EQ(first_c.sequence, 2u);
  // A core that only ever saw C produces exactly the same first output: nothing of A is left.
  oc::ControllerCore fresh(*kin_, params_, {});
  Inputs only_c = in_;
  only_c.command = c;
  const oc::TickOutput reference = fresh.tick(only_c.at(0.004));
  EXPECT_LT((first_c.qdot - reference.qdot).norm(), 1e-12);
  EXPECT_GT(first_c.qdot.norm(), 1e-3);
}

TEST_F(CoreTest, ResentCommandKeepsTheRunningControllerAndItsAnchor) {
  send(impedanceCommand(1, Eigen::Vector3d::Zero(), 0.0), 0.0);
  in_.q[0] += 0.02;  // pushed away: the stiffness pulls back toward the anchor
  const oc::TickOutput out = send(impedanceCommand(1, Eigen::Vector3d::Zero(), 0.0), 0.002);
  EXPECT_FALSE(out.switched);
  EXPECT_GT(out.qdot.norm(), 1e-3);
  EXPECT_LT(out.qdot[0], 0.0);  // back toward where it was anchored
}

TEST_F(CoreTest, HoldCommandStopsImmediatelyAndKeepsTheHandInflated) {
  oc::CommandSpec grasp = impedanceCommand(1, Eigen::Vector3d::UnitZ(), 0.02);
  grasp.hand_inflation = 1.0;
  EXPECT_DOUBLE_EQ(send(grasp, 0.0).hand_inflation, 1.0);
  oc::CommandSpec hold;
  hold.sequence = 2;
  hold.type = oc::kHold;
  hold.reason = "supervisor lost";
  hold.hand_inflation = -1.0;  // the supervisor's HOLD: "keep the hand as it is"
  const oc::TickOutput out = send(hold, 0.002);
  EXPECT_TRUE(out.holding);
  EXPECT_EQ(out.qdot.norm(), 0.0);
  EXPECT_NE(out.hold_reason.find("supervisor lost"), std::string::npos) << out.hold_reason;
  EXPECT_DOUBLE_EQ(out.hand_inflation, 1.0);
}

TEST_F(CoreTest, BadCommandsHoldWithTheReason) {
  struct Case {
    oc::CommandSpec cmd;
    std::string expect;
  };
  std::vector<Case> cases;
  oc::CommandSpec unknown = impedanceCommand(10, Eigen::Vector3d::UnitZ(), 0.02);
  unknown.type = 9;
  cases.push_back({unknown, "unknown controller type 9"});
  cases.push_back({impedanceCommand(11, Eigen::Vector3d(1, 1, 0), 0.02), "not a unit vector"});
  cases.push_back({impedanceCommand(12, Eigen::Vector3d::UnitZ(), NAN), "speed"});
  oc::CommandSpec bad_wrench = impedanceCommand(13, Eigen::Vector3d::UnitZ(), 0.02);
  bad_wrench.desired_wrench[2] = NAN;
  cases.push_back({bad_wrench, "desired_wrench"});
  oc::CommandSpec view = impedanceCommand(14, Eigen::Vector3d::UnitZ(), 0.0);
  view.type = oc::kIbvs;
  view.target_view = "no_such_view";
  cases.push_back({view, "unknown target_view 'no_such_view'"});
  oc::CommandSpec hand = impedanceCommand(15, Eigen::Vector3d::UnitZ(), 0.0);
  hand.hand_inflation = 1.5;
  cases.push_back({hand, "hand_inflation"});
  double t = 0.0;
  for (const auto& c : cases) {
    send(impedanceCommand(c.cmd.sequence + 100, Eigen::Vector3d::UnitZ(), 0.02), t += 0.002);
    const oc::TickOutput out = send(c.cmd, t += 0.002);
    EXPECT_TRUE(out.holding) << c.expect;
    EXPECT_EQ(out.qdot.norm(), 0.0) << c.expect;
    EXPECT_NE(out.hold_reason.find(c.expect), std::string::npos) << out.hold_reason;
  }
}

TEST_F(CoreTest, StaleJointStatesHoldAndFreshOnesResume) {
  send(impedanceCommand(1, Eigen::Vector3d::UnitZ(), 0.02), 0.0);
  oc::TickInputs in = in_.at(1.0);
  in.joint_time = 1.0 - params_.joint_state_timeout - 0.001;
  in.command_time = 1.0;
  oc::TickOutput out = core_->tick(in);
  EXPECT_TRUE(out.holding);
  EXPECT_EQ(out.qdot.norm(), 0.0);
  EXPECT_NE(out.hold_reason.find("joint_states stale"), std::string::npos) << out.hold_reason;
  in.joint_time = 1.0 - params_.joint_state_timeout + 0.001;  // just inside the timeout
  out = core_->tick(in);
  EXPECT_FALSE(out.holding) << out.hold_reason;
  EXPECT_GT(out.qdot.norm(), 0.0);
}

TEST_F(CoreTest, StaleOrMissingWrenchHoldsTheImpedanceController) {
  send(impedanceCommand(1, Eigen::Vector3d::UnitZ(), 0.02), 0.0);
  oc::TickInputs in = in_.at(0.5);
  in.wrench_time = 0.5 - params_.wrench_timeout - 0.01;
  EXPECT_NE(core_->tick(in).hold_reason.find("wrench stale"), std::string::npos);
  in.wrench = nullptr;
  EXPECT_NE(core_->tick(in).hold_reason.find("no valid wrench"), std::string::npos);
  in = in_.at(0.6);
  EXPECT_FALSE(core_->tick(in).holding);
}

TEST_F(CoreTest, CommandTimeoutHolds) {
  send(impedanceCommand(1, Eigen::Vector3d::UnitZ(), 0.02), 0.0);
  oc::TickInputs in = in_.at(10.0);
  in.command_time = 10.0 - params_.command_timeout - 0.1;
  const oc::TickOutput out = core_->tick(in);
  EXPECT_TRUE(out.holding);
  EXPECT_NE(out.hold_reason.find("command stale"), std::string::npos) << out.hold_reason;
}

TEST(JointStateInput, ReordersByNameAndRejectsBadMessages) {
  const std::vector<std::string> chain = {"wam_j1", "wam_j2", "wam_j3"};
  Eigen::VectorXd q;
  EXPECT_EQ(oc::jointStateToChainOrder({"wam_j3", "wam_j1", "wam_j2"}, {3, 1, 2}, chain, &q), "");
  EXPECT_EQ(q, Eigen::Vector3d(1, 2, 3));
  EXPECT_NE(oc::jointStateToChainOrder({"wam_j1", "wam_j2"}, {1, 2}, chain, &q).find("wam_j3"),
            std::string::npos);
  EXPECT_NE(oc::jointStateToChainOrder(chain, {1, 2}, chain, &q), "");
  EXPECT_NE(oc::jointStateToChainOrder(chain, {1, NAN, 3}, chain, &q).find("not finite"),
            std::string::npos);
}

TEST(Params, ValidationNamesTheKeyAndValue) {
  oc::CoreParams p;
  EXPECT_EQ(oc::validateParams(p), "");
  p.ibvs.ratio_test = 1.5;
  EXPECT_EQ(oc::validateParams(p), "ibvs/ratio_test = 1.5: must be in (0, 1]");
  p = oc::CoreParams();
  p.ibvs.outlier_check = "homography";
  EXPECT_EQ(oc::validateParams(p),
            "ibvs/outlier_check = 'homography': must be 'pnp' or 'fundamental'");
  p = oc::CoreParams();
  p.ibvs.inlier_reprojection_px = 0;
  EXPECT_EQ(oc::validateParams(p), "ibvs/inlier_reprojection_px = 0: must be > 0");
  p = oc::CoreParams();
  p.safety.max_linear_speed = -1;
  EXPECT_EQ(oc::validateParams(p), "max_linear_speed = -1: must be > 0");
  p = oc::CoreParams();
  p.ball.search_height = 0.1;  // below approach_height 0.2
  EXPECT_EQ(oc::validateParams(p),
            "ball_servo/search_height = 0.1: must be >= ball_servo/approach_height (0.2)");
  p = oc::CoreParams();
  p.safety.limit_avoidance_band = -0.1;
  EXPECT_EQ(oc::validateParams(p), "limit_avoidance_band = -0.1: must be >= 0");
  p = oc::CoreParams();
  p.safety.dls_damping_max = -0.1;
  EXPECT_EQ(oc::validateParams(p), "dls_damping_max = -0.1: must be >= 0");
  p = oc::CoreParams();
  p.ball.search_step = 0.0;
  EXPECT_EQ(oc::validateParams(p), "ball_servo/search_step = 0: must be > 0");
  p = oc::CoreParams();
  p.ball.search_sweep = -0.2;
  EXPECT_EQ(oc::validateParams(p), "ball_servo/search_sweep = -0.2: must be >= 0");
}

// --- contact force guard ----------------------------------------------------------------------

namespace {

oc::SafetyParams guardedParams() {
  oc::SafetyParams p = safetyParams();
  p.max_contact_force = 60.0;
  p.force_backoff_speed = 0.02;
  return p;
}

}  // namespace

TEST(ForceGuard, BelowTheLimitOrSwitchedOffTheTwistIsUnchanged) {
  auto kin = loadKinematics();
  oc::Vector6d twist;
  twist << 0.05, -0.02, 0.01, 0.1, 0.0, 0.0;
  oc::SaturationFlags flags;
  const oc::SafetyLimiter guarded(kin->limits(), guardedParams());
  EXPECT_EQ(guarded.guardContactForce(twist, Eigen::Vector3d(0, 0, 59.0), &flags), twist);
  EXPECT_FALSE(flags.any());
  const oc::SafetyLimiter off(kin->limits(), safetyParams());  // max_contact_force = 0
  EXPECT_FALSE(off.forceGuardEnabled());
  EXPECT_EQ(off.guardContactForce(twist, Eigen::Vector3d(0, 0, 500.0), &flags), twist);
  EXPECT_FALSE(flags.any());
}

TEST(ForceGuard, AboveTheLimitStopsPushingAndBacksOff) {
  auto kin = loadKinematics();
  const oc::SafetyLimiter safety(kin->limits(), guardedParams());
  // The environment pushes the tool along +x with 80 N; the controller drives into it (-x).
  oc::Vector6d twist;
  twist << -0.05, 0.03, 0.0, 0.0, 0.0, 0.2;
  oc::SaturationFlags flags;
  const oc::Vector6d out = safety.guardContactForce(twist, Eigen::Vector3d(80.0, 0, 0), &flags);
  EXPECT_TRUE(flags.force_guard);
  EXPECT_TRUE(flags.any());
  EXPECT_NEAR(out[0], 0.02, 1e-12);  // backs off along the force at the back-off speed
  EXPECT_NEAR(out[1], 0.03, 1e-12);  // motion along the contact surface is kept
  EXPECT_NEAR(out[5], 0.2, 1e-12);   // rotation is not the guard's business
  // Moving away already: kept, plus the back-off.
  twist << 0.01, 0.0, 0.0, 0.0, 0.0, 0.0;
  EXPECT_NEAR(safety.guardContactForce(twist, Eigen::Vector3d(80.0, 0, 0), &flags)[0], 0.03, 1e-12);
}

TEST(ForceGuard, ThroughTheWholeChainTheToolMovesAwayFromTheContact) {
  auto kin = loadKinematics();
  const oc::SafetyLimiter safety(kin->limits(), guardedParams());
  const Eigen::VectorXd q = workingConfiguration();
  const Eigen::Vector3d force(0.0, -50.0, -50.0);  // 70.7 N
  oc::Vector6d twist = oc::Vector6d::Zero();
  twist.head<3>() = -0.1 * force.normalized();  // pushing hard into it
  oc::SaturationFlags flags;
  const Eigen::VectorXd qdot =
      safety.toJointVelocities(q, kin->toolJacobian(q), twist, &flags, &force);
  EXPECT_TRUE(flags.force_guard);
  const oc::Vector6d achieved = kin->toolJacobian(q) * qdot;
  EXPECT_NEAR(achieved.head<3>().dot(force.normalized()), 0.02, 2e-3);
  // A non-finite force cannot be judged: no motion.
  const Eigen::Vector3d bad(NAN, 0.0, 0.0);
  EXPECT_EQ(safety.toJointVelocities(q, kin->toolJacobian(q), twist, &flags, &bad).norm(), 0.0);
}

TEST(ForceGuard, RandomTwistsForcesAndPosesGiveFiniteLimitedVelocities) {
  // Fixed seed: deterministic. Inputs include huge, tiny and non-finite values.
  auto kin = loadKinematics();
  const oc::SafetyLimiter safety(kin->limits(), guardedParams());
  std::mt19937 rng(20261213);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const double specials[] = {0.0, 1e-300, 1e300, -1e300, NAN, INFINITY, -INFINITY};
  auto draw = [&](double scale) {
    const double u = unit(rng);
    if (u > 0.9) return specials[static_cast<int>(std::abs(unit(rng)) * 6.999)];
    return scale * u;
  };
  for (int k = 0; k < 2000; ++k) {
    Eigen::VectorXd q(7);
    for (int i = 0; i < 7; ++i) q[i] = unit(rng) > 0.98 ? draw(10.0) : 3.0 * unit(rng);
    oc::Vector6d twist;
    for (int i = 0; i < 6; ++i) twist[i] = draw(2.0);
    Eigen::Vector3d force;
    for (int i = 0; i < 3; ++i) force[i] = draw(200.0);
    oc::SaturationFlags flags;
    const Eigen::VectorXd qdot = safety.toJointVelocities(
        q, kin->toolJacobian(q.unaryExpr([](double v) { return std::isfinite(v) ? v : 0.0; })),
        twist, &flags, &force);
    ASSERT_EQ(qdot.size(), 7);
    ASSERT_TRUE(qdot.allFinite()) << "case " << k;
    for (int i = 0; i < 7; ++i) ASSERT_LE(std::abs(qdot[i]), 0.5 + 1e-9) << "case " << k;
  }
}

TEST_F(CoreTest, WithTheForceGuardOnEveryControllerNeedsAFreshWrench) {
  params_.safety.max_contact_force = 60.0;
  core_ = std::make_unique<oc::ControllerCore>(*kin_, params_,
                                               std::vector<std::shared_ptr<const oc::GoalView>>());
  send(impedanceCommand(1, Eigen::Vector3d::UnitZ(), 0.02), 0.0);
  oc::TickInputs in = in_.at(1.0);
  in.wrench_time = 1.0 - params_.wrench_timeout - 0.002;
  const oc::TickOutput out = core_->tick(in);
  EXPECT_TRUE(out.holding);
  EXPECT_NE(out.hold_reason.find("wrench stale"), std::string::npos) << out.hold_reason;
  in.wrench = nullptr;
  EXPECT_EQ(core_->tick(in).hold_reason, "no valid wrench yet");
}

TEST_F(CoreTest, TheGuardBacksOffWhenTheContactForceIsTooHigh) {
  params_.safety.max_contact_force = 60.0;
  core_ = std::make_unique<oc::ControllerCore>(*kin_, params_,
                                               std::vector<std::shared_ptr<const oc::GoalView>>());
  // Drive along tool z while the environment pushes back along -z (tool frame) with 90 N.
  in_.wrench << 0.0, 0.0, -90.0, 0.0, 0.0, 0.0;
  const oc::TickOutput out = send(impedanceCommand(1, Eigen::Vector3d::UnitZ(), 0.05), 0.0);
  ASSERT_FALSE(out.holding) << out.hold_reason;
  EXPECT_TRUE(out.saturation.force_guard);
  const oc::Vector6d twist = kin_->toolJacobian(in_.q) * out.qdot;
  const Eigen::Vector3d z_tool = kin_->toolPose(in_.q).linear().col(2);
  EXPECT_LT(twist.head<3>().dot(z_tool), 0.0);  // away from the contact, not into it
}

TEST(Params, ForceGuardParametersAreValidated) {
  oc::CoreParams p;
  p.safety.max_contact_force = -5;
  EXPECT_EQ(oc::validateParams(p), "max_contact_force = -5: must be >= 0");
  p = oc::CoreParams();
  p.safety.force_backoff_speed = NAN;
  EXPECT_NE(oc::validateParams(p).find("force_backoff_speed"), std::string::npos);
}

// --- workspace box ----------------------------------------------------------------------------

namespace {

// A box around the working configuration's tool position, its +x face `ahead` m in front.
oc::SafetyParams boxedParams(const Eigen::Vector3d& tool, double ahead) {
  oc::SafetyParams p = safetyParams();  // max_linear_speed 0.1
  p.workspace_min = tool - Eigen::Vector3d::Constant(0.5);
  p.workspace_max = tool + Eigen::Vector3d::Constant(0.5);
  p.workspace_max.x() = tool.x() + ahead;
  p.workspace_band = 0.05;
  p.workspace_recovery_gain = 2.0;
  return p;
}

}  // namespace

TEST(Workspace, ClearOfTheBandOrWithTheDefaultBoxTheTwistIsUnchanged) {
  auto kin = loadKinematics();
  const Eigen::VectorXd q = workingConfiguration();
  const Eigen::Vector3d tool = kin->toolPose(q).translation();
  oc::Vector6d twist;
  twist << 3.0, -2.0, 1.0, 0.3, 0.0, -0.2;  // over the cap: capTwist's business, not the box's
  oc::SaturationFlags flags;
  const oc::SafetyLimiter boxed(kin->limits(), boxedParams(tool, 0.05));
  EXPECT_EQ(boxed.limitWorkspace(tool, twist, &flags), twist);
  const oc::SafetyLimiter unboxed(kin->limits(), safetyParams());  // infinite: off
  EXPECT_EQ(unboxed.limitWorkspace(tool + Eigen::Vector3d(1e6, 0, 0), twist, &flags), twist);
  EXPECT_FALSE(flags.any());
  // The whole chain is bit-identical with and without a box the tool is clear of.
  const Eigen::VectorXd with =
      boxed.toJointVelocities(q, kin->toolJacobian(q), twist, &flags, nullptr, &tool);
  EXPECT_EQ(with, unboxed.toJointVelocities(q, kin->toolJacobian(q), twist, &flags));
}

TEST(Workspace, NearAFaceTheSpeedTowardItRampsDownAndAlongItStaysFree) {
  auto kin = loadKinematics();
  const Eigen::Vector3d tool = kin->toolPose(workingConfiguration()).translation();
  const oc::SafetyLimiter safety(kin->limits(), boxedParams(tool, 0.02));  // 0.4 of the band
  oc::Vector6d twist;
  twist << 0.08, 0.03, -0.02, 0.0, 0.0, 0.3;
  oc::SaturationFlags flags;
  const oc::Vector6d out = safety.limitWorkspace(tool, twist, &flags);
  EXPECT_TRUE(flags.workspace);
  EXPECT_TRUE(flags.any());
  EXPECT_NEAR(out[0], 0.4 * 0.1, 1e-12);      // toward the face: max_linear_speed * room / band
  EXPECT_EQ(out.tail<5>(), twist.tail<5>());  // along the face and the rotation: kept
  // Moving away from the face is never limited.
  twist[0] = -0.08;
  flags = oc::SaturationFlags();
  EXPECT_EQ(safety.limitWorkspace(tool, twist, &flags), twist);
  EXPECT_FALSE(flags.workspace);
}

TEST(Workspace, OutsideTheBoxTheToolIsBroughtBackIn) {
  auto kin = loadKinematics();
  const Eigen::Vector3d tool = kin->toolPose(workingConfiguration()).translation();
  const oc::SafetyLimiter safety(kin->limits(), boxedParams(tool, -0.01));  // 1 cm out
  oc::Vector6d twist = oc::Vector6d::Zero();
  oc::SaturationFlags flags;
  EXPECT_NEAR(safety.limitWorkspace(tool, twist, &flags)[0], -2.0 * 0.01, 1e-12);
  EXPECT_TRUE(flags.workspace);
  twist[0] = 0.05;  // still driving out: reversed
  EXPECT_NEAR(safety.limitWorkspace(tool, twist, &flags)[0], -0.02, 1e-12);
  twist[0] = -0.08;  // coming back faster already: kept
  EXPECT_NEAR(safety.limitWorkspace(tool, twist, &flags)[0], -0.08, 1e-12);
  // Far out, the recovery is capped at the linear speed cap.
  const oc::SafetyLimiter far(kin->limits(), boxedParams(tool, -1.0));
  EXPECT_NEAR(far.limitWorkspace(tool, oc::Vector6d::Zero(), &flags)[0], -0.1, 1e-12);
}

TEST(Workspace, DrivenAtTheFaceThroughTheWholeChainTheToolStopsThere) {
  // 4 s of a controller asking for 0.1 m/s through a face 5 cm ahead (the linear drawer
  // baseline's retreat): the tool slides along the face and does not cross it.
  auto kin = loadKinematics();
  Eigen::VectorXd q = workingConfiguration();
  const Eigen::Vector3d start = kin->toolPose(q).translation();
  const oc::SafetyParams p = boxedParams(start, 0.05);
  const oc::SafetyLimiter safety(kin->limits(), p);
  oc::Vector6d twist;
  twist << 0.1, 0.02, 0.0, 0.0, 0.0, 0.0;
  double furthest = -1.0;
  bool flagged = false;
  for (int k = 0; k < 2000; ++k) {
    const Eigen::Vector3d tool = kin->toolPose(q).translation();
    furthest = std::max(furthest, tool.x() - p.workspace_max.x());
    oc::SaturationFlags flags;
    q += safety.toJointVelocities(q, kin->toolJacobian(q), twist, &flags, nullptr, &tool) * 0.002;
    flagged = flagged || flags.workspace;
  }
  const Eigen::Vector3d end = kin->toolPose(q).translation();
  EXPECT_TRUE(flagged);
  EXPECT_LT(furthest, 0.002);  // the DLS does not follow the twist exactly: a few mm at most
  EXPECT_GT(end.x() - start.x(), 0.04);  // it did go up to the face
  EXPECT_GT(end.y() - start.y(), 0.05);  // and kept moving along it
  // A non-finite tool position cannot be judged: no motion.
  const Eigen::Vector3d bad(0.0, NAN, 0.0);
  oc::SaturationFlags flags;
  EXPECT_EQ(safety.toJointVelocities(q, kin->toolJacobian(q), twist, &flags, nullptr, &bad).norm(),
            0.0);
}

TEST(Workspace, WhenTheJointRulesBendAPullTheToolStillStopsAtTheFloor) {
  // The linear drawer baseline, seed 1 undisturbed, 18 s in (bag): grasp and pull
  // without the handle draws the tool toward the robot. J2, J4 and J6 reach their margins, and
  // the clamped joints turn the pull downward. Limiting the twist alone let the tool sink 7 cm
  // through the box's floor; the check on the joint motion (keepInWorkspace) stops it there.
  auto kin = loadKinematics();
  oc::SafetyParams p = safetyParams();
  p.max_linear_speed = 0.15;
  p.workspace_min = Eigen::Vector3d(-0.17, -0.97, -0.32);  // config/controller.yaml
  p.workspace_max = Eigen::Vector3d(1.27, 0.97, 1.37);
  const oc::SafetyLimiter safety(kin->limits(), p);
  Eigen::VectorXd start(7);
  start << -0.11, 0.98, -0.02, 2.65, -0.17, -1.45, -0.11;
  oc::Vector6d pull = oc::Vector6d::Zero();
  pull[0] = -0.1;
  for (const bool whole_chain : {false, true}) {
    Eigen::VectorXd q = start;
    double lowest = 1.0;
    bool joints_clamped = false;
    for (int k = 0; k < 4000; ++k) {  // 8 s
      const Eigen::Vector3d tool = kin->toolPose(q).translation();
      lowest = std::min(lowest, tool.z());
      const oc::Matrix6Xd jacobian = kin->toolJacobian(q);
      oc::SaturationFlags flags;
      const Eigen::VectorXd qdot =
          whole_chain ? safety.toJointVelocities(q, jacobian, pull, &flags, nullptr, &tool)
                      : safety.limitJoints(
                            q,
                            safety.resolveWithLimits(
                                q, jacobian,
                                safety.capTwist(safety.limitWorkspace(tool, pull, &flags), &flags)),
                            &flags);
      joints_clamped = joints_clamped || flags.joint_limit;
      q += qdot * 0.002;
    }
    EXPECT_TRUE(joints_clamped) << whole_chain;
    if (whole_chain) {
      EXPECT_GT(lowest, p.workspace_min.z() - 1e-3);
    } else {
      EXPECT_LT(lowest, p.workspace_min.z() - 0.05);  // the case the check exists for
    }
  }
}

TEST_F(CoreTest, TheCoreKeepsTheToolInsideTheWorkspaceBox) {
  const Eigen::Vector3d tool = kin_->toolPose(in_.q).translation();
  const Eigen::Vector3d z_tool = kin_->toolPose(in_.q).linear().col(2);
  // The box's faces 1 cm from the tool on every side: any motion of the tool origin is slowed.
  params_.safety.workspace_min = tool - Eigen::Vector3d::Constant(0.01);
  params_.safety.workspace_max = tool + Eigen::Vector3d::Constant(0.01);
  params_.safety.workspace_band = 0.05;
  core_ = std::make_unique<oc::ControllerCore>(*kin_, params_,
                                               std::vector<std::shared_ptr<const oc::GoalView>>());
  const oc::TickOutput out = send(impedanceCommand(1, Eigen::Vector3d::UnitZ(), 0.1), 0.0);
  ASSERT_FALSE(out.holding) << out.hold_reason;
  EXPECT_TRUE(out.saturation.workspace);
  const oc::Vector6d twist = kin_->toolJacobian(in_.q) * out.qdot;
  EXPECT_GT(twist.head<3>().dot(z_tool), 0.0);                          // still the commanded way
  EXPECT_LT(twist.head<3>().cwiseAbs().maxCoeff(), 0.2 * 0.15 + 2e-3);  // room / band of the cap
}

TEST(Params, WorkspaceBoxIsValidated) {
  oc::CoreParams p;
  p.safety.workspace_min = Eigen::Vector3d(-1, -1, -1);
  p.safety.workspace_max = Eigen::Vector3d(1, -2, 1);
  EXPECT_EQ(oc::validateParams(p), "workspace/min[1] = -1: must be < workspace/max[1] (-2)");
  p.safety.workspace_max.y() = NAN;
  EXPECT_NE(oc::validateParams(p).find("workspace/min[1]"), std::string::npos);
  p = oc::CoreParams();
  EXPECT_EQ(oc::validateParams(p), "");  // the default (infinite) box is valid: off
  p.safety.workspace_band = -0.1;
  EXPECT_EQ(oc::validateParams(p), "workspace_band = -0.1: must be >= 0");
}

TEST(Safety, AccelerationLimitScalesTheStepKeepsItsDirectionAndClampsLateTicks) {
  auto kin = loadKinematics();
  oc::SafetyParams p = safetyParams();
  p.max_joint_acceleration = 2.0;
  const oc::SafetyLimiter safety(kin->limits(), p);
  Eigen::VectorXd previous = Eigen::VectorXd::Zero(7);
  previous[1] = 0.3;
  Eigen::VectorXd wanted = Eigen::VectorXd::Zero(7);
  wanted[1] = -0.3;  // a reversal
  wanted[3] = 0.15;
  oc::SaturationFlags flags;
  const Eigen::VectorXd out = safety.limitAcceleration(previous, wanted, 0.002, &flags);
  EXPECT_TRUE(flags.acceleration);
  EXPECT_NEAR((out - previous).cwiseAbs().maxCoeff(), 2.0 * 0.002, 1e-12);
  const Eigen::VectorXd step = out - previous, asked = wanted - previous;
  EXPECT_NEAR(step.normalized().dot(asked.normalized()), 1.0, 1e-12);  // same direction
  // A tick 1 s late may still only change as much as one of kMaxAccelerationStep.
  oc::SaturationFlags late;
  const Eigen::VectorXd after_gap = safety.limitAcceleration(previous, wanted, 1.0, &late);
  EXPECT_NEAR((after_gap - previous).cwiseAbs().maxCoeff(),
              2.0 * oc::SafetyLimiter::kMaxAccelerationStep, 1e-12);
  // Time standing still or running back allows no change; a small step passes unchanged.
  oc::SaturationFlags none;
  EXPECT_LT((safety.limitAcceleration(previous, wanted, -0.5, &none) - previous).norm(), 1e-15);
  Eigen::VectorXd near = previous;
  near[1] += 0.001;
  oc::SaturationFlags small;
  EXPECT_EQ(safety.limitAcceleration(previous, near, 0.002, &small), near);
  EXPECT_FALSE(small.acceleration);
  // Off: unchanged.
  p.max_joint_acceleration = 0.0;
  oc::SaturationFlags off;
  EXPECT_EQ(oc::SafetyLimiter(kin->limits(), p).limitAcceleration(previous, wanted, 0.002, &off),
            wanted);
}

TEST(CoreRamp, AReversingSwitchRampsEveryTickAndAHoldStillStopsAtOnce) {
  auto kin = loadKinematics();
  oc::CoreParams params;
  params.safety.max_joint_acceleration = 4.0;  // off as shipped; doc/controllers.md measured it
  const double per_tick = params.safety.max_joint_acceleration * 0.002 + 1e-12;
  oc::ControllerCore core(*kin, params, {});
  Inputs in;
  in.q = workingConfiguration();
  in.have_command = true;
  in.command = impedanceCommand(1, Eigen::Vector3d::UnitZ(), 0.05);
  Eigen::VectorXd previous = Eigen::VectorXd::Zero(7);
  double t = 0.0;
  for (int i = 0; i < 200; ++i, t += 0.002) {  // 0.4 s: up to speed
    const oc::TickOutput out = core.tick(in.at(t));
    ASSERT_FALSE(out.holding) << out.hold_reason;
    EXPECT_LE((out.qdot - previous).cwiseAbs().maxCoeff(), per_tick) << "tick " << i;
    previous = out.qdot;
  }
  const Eigen::Vector3d z_tool = kin->toolPose(in.q).linear().col(2);
  EXPECT_NEAR((kin->toolJacobian(in.q) * previous).head<3>().dot(z_tool), 0.05, 2e-3);
  // The supervisor flips to the opposite motion: the command passes through zero gradually.
  in.command = impedanceCommand(2, -Eigen::Vector3d::UnitZ(), 0.05);
  bool ramped = false;
  for (int i = 0; i < 200; ++i, t += 0.002) {
    const oc::TickOutput out = core.tick(in.at(t));
    EXPECT_LE((out.qdot - previous).cwiseAbs().maxCoeff(), per_tick) << "tick " << i;
    ramped = ramped || out.saturation.acceleration;
    previous = out.qdot;
  }
  EXPECT_TRUE(ramped);
  EXPECT_NEAR((kin->toolJacobian(in.q) * previous).head<3>().dot(z_tool), -0.05, 2e-3);
  // A HOLD is a stop, not a ramp: zero on its first tick.
  oc::CommandSpec hold;
  hold.sequence = 3;
  hold.type = oc::kHold;
  in.command = hold;
  EXPECT_EQ(core.tick(in.at(t)).qdot.norm(), 0.0);
}
