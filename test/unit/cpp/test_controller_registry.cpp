// The controller registry: a controller type is one class and one registration. A dummy type (a
// constant tool twist under a type code the message does not use) runs through ControllerCore
// like the built-in ones: selection by command, the stale-input hold from its declared needs,
// the lifecycle calls, and the stop when the selection moves away from it.
#include <gtest/gtest.h>

#include <memory>

#include "test_helpers.h"

namespace {

using namespace obs_test;

constexpr int kConstantTwist = 200;  // unused by msg/ControllerCommand.msg

// What the core did with the dummy controllers it built (the test keeps it; the core owns them).
struct Calls {
  int starting = 0, updates = 0, stopping = 0;
  int peer_started = -1;  // type of the last other controller started
  double reconfigured_speed = 0.0;
};

// Moves the tool at a constant speed along base x; needs the wrench (as the contact controllers).
class ConstantTwistController : public oc::Controller {
 public:
  explicit ConstantTwistController(Calls* calls) : calls_(calls) {}
  oc::ControllerNeeds needs() const override { return {true, false}; }
  std::string checkCommand(const oc::CommandSpec& cmd) const override {
    return cmd.speed > 0.0 ? "" : "speed must be > 0";
  }
  void starting(const oc::CommandSpec& cmd, const oc::ControlInput&) override {
    ++calls_->starting;
    speed_ = cmd.speed;
  }
  oc::ControlResult update(const oc::ControlInput& input) override {
    ++calls_->updates;
    EXPECT_TRUE(input.in.wrench);  // declared, so present and fresh
    oc::ControlResult out;
    out.twist[0] = speed_;
    return out;
  }
  void stopping() override { ++calls_->stopping; }
  void peerStarting(int type) override { calls_->peer_started = type; }
  void reconfigure(const oc::CoreParams& params) override {
    calls_->reconfigured_speed = params.safety.max_linear_speed;
  }

 private:
  Calls* calls_;
  double speed_ = 0.0;
};

oc::CommandSpec constantTwistCommand(uint32_t sequence, double speed) {
  oc::CommandSpec c;
  c.sequence = sequence;
  c.state = "test";
  c.controller = "constant_" + std::to_string(sequence);
  c.type = kConstantTwist;
  c.speed = speed;
  return c;
}

class RegistryTest : public ::testing::Test {
 protected:
  void SetUp() override {
    kin_ = loadKinematics();
    params_.safety.max_joint_acceleration = 0.0;  // the twist reaches the joints at once
    registry_ = oc::ControllerRegistry::builtin();
    ASSERT_TRUE(
        registry_.add(kConstantTwist, "CONSTANT_TWIST", [this](const oc::ControllerContext&) {
          return std::make_unique<ConstantTwistController>(&calls_);
        }));
    core_ = std::make_unique<oc::ControllerCore>(
        *kin_, params_, std::vector<std::shared_ptr<const oc::GoalView>>{}, registry_);
    in_.q = workingConfiguration();
    in_.have_command = true;
  }

  std::unique_ptr<oc::ArmKinematics> kin_;
  oc::CoreParams params_;
  oc::ControllerRegistry registry_;
  Calls calls_;
  std::unique_ptr<oc::ControllerCore> core_;
  Inputs in_;
};

TEST(Registry, HoldsTheBuiltInTypesAndRefusesHoldAndTakenCodes) {
  const oc::ControllerRegistry& builtin = oc::ControllerRegistry::builtin();
  EXPECT_STREQ(builtin.name(oc::kIbvs), "IBVS");
  EXPECT_STREQ(builtin.name(oc::kBallServo), "BALL_SERVO");
  EXPECT_STREQ(builtin.name(oc::kImpedance), "IMPEDANCE");
  EXPECT_STREQ(builtin.name(oc::kHold), "HOLD");
  EXPECT_STREQ(builtin.name(kConstantTwist), "UNKNOWN");
  EXPECT_EQ(builtin.entries().size(), 3u);
  oc::ControllerRegistry r = builtin;
  auto make = [](const oc::ControllerContext&) -> std::unique_ptr<oc::Controller> {
    return nullptr;
  };
  EXPECT_FALSE(r.add(oc::kHold, "X", make));       // HOLD is the core's own
  EXPECT_FALSE(r.add(oc::kImpedance, "X", make));  // taken
  EXPECT_FALSE(r.add(256, "X", make));             // not a uint8
  EXPECT_TRUE(r.add(kConstantTwist, "X", make));
}

TEST_F(RegistryTest, ARegisteredTypeRunsWhenTheCommandNamesIt) {
  EXPECT_EQ(calls_.reconfigured_speed, 0.0);
  in_.command = constantTwistCommand(1, 0.05);
  oc::TickOutput out = core_->tick(in_.at(1.0));
  ASSERT_FALSE(out.holding) << out.hold_reason;
  EXPECT_TRUE(out.switched);
  EXPECT_EQ(out.type, kConstantTwist);
  EXPECT_STREQ(core_->typeName(out.type), "CONSTANT_TWIST");
  EXPECT_EQ(calls_.starting, 1);
  EXPECT_EQ(calls_.updates, 1);
  // The joints move the tool along base x at the controller's speed.
  const oc::Vector6d twist = kin_->toolJacobian(in_.q) * out.qdot;
  EXPECT_NEAR(twist[0], 0.05, 1e-3);
  EXPECT_LT(twist.tail<5>().norm(), 1e-3);
  // The same selection again is the same activation.
  out = core_->tick(in_.at(1.002));
  EXPECT_FALSE(out.switched);
  EXPECT_EQ(calls_.starting, 1);
  EXPECT_EQ(calls_.updates, 2);
  // Live parameters reach it.
  oc::CoreParams live = params_;
  live.safety.max_linear_speed = 0.1;
  core_->setParams(live);
  EXPECT_EQ(calls_.reconfigured_speed, 0.1);
}

TEST_F(RegistryTest, ItsDeclaredNeedsHoldTheArmWhileTheyAreStale) {
  in_.command = constantTwistCommand(1, 0.05);
  oc::TickInputs in = in_.at(1.0);
  in.wrench = nullptr;
  oc::TickOutput out = core_->tick(in);
  EXPECT_TRUE(out.holding);
  EXPECT_EQ(out.hold_reason, "no valid wrench yet");
  EXPECT_EQ(out.type, kConstantTwist);
  EXPECT_EQ(out.qdot.norm(), 0.0);
  EXPECT_EQ(calls_.starting, 0);  // started only once its inputs are fresh
  in = in_.at(1.1);
  in.wrench_time = 1.1 - params_.wrench_timeout - 0.01;
  out = core_->tick(in);
  EXPECT_NE(out.hold_reason.find("wrench stale"), std::string::npos) << out.hold_reason;
  EXPECT_EQ(calls_.updates, 0);
  out = core_->tick(in_.at(1.2));
  EXPECT_FALSE(out.holding) << out.hold_reason;
  EXPECT_EQ(calls_.starting, 1);
  EXPECT_EQ(calls_.updates, 1);
  // A bad command of its type is its own to judge: HOLD with its reason.
  in_.command = constantTwistCommand(2, 0.0);
  out = core_->tick(in_.at(1.3));
  EXPECT_TRUE(out.holding);
  EXPECT_EQ(out.hold_reason, "bad command: speed must be > 0");
  EXPECT_EQ(calls_.stopping, 1);
}

TEST_F(RegistryTest, SwitchingAwayStopsItBeforeTheNextControllerStarts) {
  in_.command = constantTwistCommand(1, 0.05);
  ASSERT_FALSE(core_->tick(in_.at(1.0)).holding);
  in_.command = impedanceCommand(2, Eigen::Vector3d::UnitZ(), 0.02);
  oc::TickOutput out = core_->tick(in_.at(1.002));
  EXPECT_FALSE(out.holding) << out.hold_reason;
  EXPECT_EQ(out.type, oc::kImpedance);
  EXPECT_EQ(calls_.stopping, 1);
  EXPECT_EQ(calls_.peer_started, oc::kImpedance);
  EXPECT_EQ(calls_.updates, 1);  // not run since
  // Back to it: a new activation; then HOLD stops it again.
  in_.command = constantTwistCommand(3, 0.05);
  EXPECT_FALSE(core_->tick(in_.at(1.004)).holding);
  EXPECT_EQ(calls_.starting, 2);
  oc::CommandSpec hold;
  hold.sequence = 4;
  hold.type = oc::kHold;
  hold.reason = "test";
  in_.command = hold;
  out = core_->tick(in_.at(1.006));
  EXPECT_TRUE(out.holding);
  EXPECT_EQ(out.hold_reason, "HOLD selected: test");
  EXPECT_EQ(calls_.stopping, 2);
}

TEST(Registry, ACoreWithoutTheTypeHoldsOnItsCommand) {
  auto kin = loadKinematics();
  oc::ControllerCore core(*kin, oc::CoreParams(), {});
  Inputs in;
  in.q = workingConfiguration();
  in.have_command = true;
  in.command = constantTwistCommand(1, 0.05);
  const oc::TickOutput out = core.tick(in.at(1.0));
  EXPECT_TRUE(out.holding);
  EXPECT_EQ(out.hold_reason, "bad command: unknown controller type 200");
  EXPECT_EQ(out.type, oc::kHold);
}

}  // namespace
