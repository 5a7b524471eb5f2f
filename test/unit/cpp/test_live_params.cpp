// ControllerCore::setParams: parameters changed while a controller runs apply from the next tick,
// and the running controller keeps its state (no reactivation).
#include <gtest/gtest.h>

#include "test_helpers.h"

namespace {

using namespace obs_test;

double maxAbs(const Eigen::VectorXd& v) { return v.cwiseAbs().maxCoeff(); }

class LiveParams : public ::testing::Test {
 protected:
  void SetUp() override {
    kin_ = loadKinematics();
    ASSERT_TRUE(kin_);
    in_.q = workingConfiguration();
    in_.command = impedanceCommand(1, Eigen::Vector3d::UnitZ(), 0.1);
    in_.have_command = true;
  }
  // Ticks at 500 Hz from `*t` for `seconds`, the arm held still; the last output.
  oc::TickOutput run(oc::ControllerCore* core, double* t, double seconds) {
    oc::TickOutput out;
    for (const double end = *t + seconds; *t < end; *t += 0.002) out = core->tick(in_.at(*t));
    return out;
  }
  std::unique_ptr<oc::ArmKinematics> kin_;
  Inputs in_;
};

TEST_F(LiveParams, ALoweredJointCapAppliesAtTheNextTickWithoutASwitch) {
  oc::CoreParams p;
  oc::ControllerCore core(*kin_, p, {});
  double t = 0.0;
  const oc::TickOutput before = run(&core, &t, 1.0);
  ASSERT_FALSE(before.holding) << before.hold_reason;
  ASSERT_GT(maxAbs(before.qdot), 0.1);  // the spring has wound up: the tool-speed cap binds

  p.safety.max_joint_velocity = 0.03;
  core.setParams(p);
  const oc::TickOutput after = core.tick(in_.at(t));
  EXPECT_FALSE(after.switched);
  EXPECT_FALSE(after.holding);
  EXPECT_LE(maxAbs(after.qdot), 0.03 + 1e-12);
  EXPECT_GT(maxAbs(after.qdot), 0.029);  // capped, not stopped
  EXPECT_TRUE(after.saturation.joint_velocity);
  EXPECT_DOUBLE_EQ(core.params().safety.max_joint_velocity, 0.03);
}

TEST_F(LiveParams, ImpedanceDampingAndDefaultStiffnessChangeTheRunningSpring) {
  oc::CoreParams p;
  p.safety.max_linear_speed = 10.0;  // no cap may hide the spring
  p.safety.max_angular_speed = 10.0;
  p.safety.max_joint_velocity = 10.0;
  oc::ControllerCore a(*kin_, p, {}), b(*kin_, p, {});
  // A held pose (no motion, the command's stiffness left to the default), anchored at the
  // working configuration; then a push moves the arm off it and the spring pulls back.
  in_.command = impedanceCommand(1, Eigen::Vector3d::UnitZ(), 0.0);
  a.tick(in_.at(0.0));
  b.tick(in_.at(0.0));
  in_.q[0] += 0.02;
  in_.q[3] -= 0.02;

  // Twice the damping halves the velocity of the held axes: the joint velocities halve.
  oc::CoreParams damped = p;
  damped.impedance.linear_damping *= 2.0;
  damped.impedance.angular_damping *= 2.0;
  b.setParams(damped);
  const oc::TickOutput pull = a.tick(in_.at(0.002));
  const oc::TickOutput halved = b.tick(in_.at(0.002));
  ASSERT_FALSE(halved.holding) << halved.hold_reason;
  EXPECT_FALSE(halved.switched);
  ASSERT_GT(maxAbs(pull.qdot), 1e-3);
  EXPECT_TRUE(halved.qdot.isApprox(0.5 * pull.qdot, 1e-6))
      << pull.qdot.transpose() << " / " << halved.qdot.transpose();

  // Zero default stiffness: nothing pulls the tool back to its rest place any more.
  oc::CoreParams soft = damped;
  soft.impedance.default_stiffness.setZero();
  b.setParams(soft);
  const oc::TickOutput limp = b.tick(in_.at(0.004));
  EXPECT_FALSE(limp.holding);
  EXPECT_LT(maxAbs(limp.qdot), 1e-9);
  // Back to the default: the same pull as before, from the same anchor (not reactivated).
  b.setParams(p);
  EXPECT_TRUE(b.tick(in_.at(0.006)).qdot.isApprox(a.tick(in_.at(0.006)).qdot, 1e-6));
}

TEST_F(LiveParams, AnIbvsDefaultGainChangeKeepsAGainTheCommandGave) {
  oc::IbvsParams p;
  oc::IbvsController with_default(p), with_gain(p);
  oc::CommandSpec cmd;
  cmd.type = oc::kIbvs;
  with_default.activate(cmd, 0, nullptr);
  cmd.servo_gain = 0.8;
  with_gain.activate(cmd, 0, nullptr);
  ASSERT_DOUBLE_EQ(with_default.gain(), 0.5);
  p.default_gain = 2.0;
  with_default.setParams(p);
  with_gain.setParams(p);
  EXPECT_DOUBLE_EQ(with_default.gain(), 2.0);
  EXPECT_DOUBLE_EQ(with_gain.gain(), 0.8);
}

}  // namespace
