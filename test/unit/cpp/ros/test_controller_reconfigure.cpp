// The controller's live parameters: cfg/Controller.cfg (the generated ControllerConfig) against
// the start-up defaults and validation, and the check of a reconfigure request (caps only lowered,
// a refusal changes nothing, messages name the parameter).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <set>

#include "controller_reconfigure.h"

namespace {

namespace oc = obs_controllers;
using online_behavior_selection::checkReconfigure;
using online_behavior_selection::ControllerConfig;
using online_behavior_selection::LiveParam;
using online_behavior_selection::liveParams;
using online_behavior_selection::toConfig;

const LiveParam& live(const std::string& name) {
  for (const LiveParam& p : liveParams())
    if (name == p.name) return p;
  throw std::out_of_range(name);
}

TEST(ControllerCfg, EveryCfgParameterIsInTheTableUnderItsOwnMember) {
  std::set<std::string> cfg, table;
  for (const auto& d : ControllerConfig::__getParamDescriptions__()) cfg.insert(d->name);
  for (const LiveParam& p : liveParams()) table.insert(p.name);
  EXPECT_EQ(cfg, table);
  for (const auto& d : ControllerConfig::__getParamDescriptions__()) {
    ControllerConfig c = ControllerConfig::__getDefault__();
    c.*live(d->name).member = 12345.5;
    boost::any value;
    d->getValue(c, value);
    EXPECT_EQ(boost::any_cast<double>(value), 12345.5) << d->name << ": another member";
  }
}

TEST(ControllerCfg, DefaultsAreTheStartUpDefaults) {
  oc::CoreParams built_in;
  for (const LiveParam& p : liveParams())
    EXPECT_EQ(ControllerConfig::__getDefault__().*p.member, p.field(built_in)) << p.name;
}

TEST(ControllerCfg, RangesAreTheStartUpValidations) {
  const ControllerConfig& min = ControllerConfig::__getMin__();
  const ControllerConfig& max = ControllerConfig::__getMax__();
  for (const LiveParam& p : liveParams()) {
    // The server clamps to [min, max] before the callback: below min the start-up validation
    // refuses (naming the start-up key), just above it accepts, and it has no maximum.
    EXPECT_EQ(max.*p.member, std::numeric_limits<double>::infinity()) << p.name;
    oc::CoreParams params;
    p.field(params) = min.*p.member - 1.0;
    EXPECT_EQ(oc::validateParams(params).rfind(std::string(p.key) + " = ", 0), 0u) << p.name;
    p.field(params) = min.*p.member + 1e-3;
    EXPECT_EQ(oc::validateParams(params), "") << p.name;
    p.field(params) = 1e9;
    EXPECT_EQ(oc::validateParams(params), "") << p.name;
  }
}

class Reconfigure : public ::testing::Test {
 protected:
  void SetUp() override {
    current_.safety.max_contact_force = 60.0;  // config/controller.yaml's
    hard_ = current_.safety;
  }
  ControllerConfig request() const {
    return toConfig(current_, ControllerConfig::__getDefault__());
  }
  oc::CoreParams current_;
  oc::SafetyParams hard_;
};

TEST_F(Reconfigure, TheCurrentValuesAreNoChange) {
  const auto out = checkReconfigure(current_, hard_, request());
  EXPECT_TRUE(out.accepted);
  EXPECT_FALSE(out.changed);
  EXPECT_EQ(out.message, "no change");
}

TEST_F(Reconfigure, AGainChangeIsAcceptedAndListed) {
  ControllerConfig r = request();
  r.impedance_linear_damping = 150.0;
  r.ball_servo_xy_gain = 2.0;
  const auto out = checkReconfigure(current_, hard_, r);
  ASSERT_TRUE(out.accepted) << out.message;
  EXPECT_TRUE(out.changed);
  EXPECT_EQ(out.message, "impedance_linear_damping 100 -> 150, ball_servo_xy_gain 1 -> 2");
  EXPECT_EQ(out.params.impedance.linear_damping, 150.0);
  EXPECT_EQ(out.params.ball.xy_gain, 2.0);
}

TEST_F(Reconfigure, ACapMayBeLoweredAndRaisedBackButNotAboveItsStartUpValue) {
  ControllerConfig r = request();
  r.max_joint_velocity = 0.2;
  auto out = checkReconfigure(current_, hard_, r);
  ASSERT_TRUE(out.accepted) << out.message;
  EXPECT_EQ(out.params.safety.max_joint_velocity, 0.2);
  current_ = out.params;

  r.max_joint_velocity = 0.5;  // back to the start-up value
  out = checkReconfigure(current_, hard_, r);
  ASSERT_TRUE(out.accepted) << out.message;
  current_ = out.params;

  r.max_joint_velocity = 0.6;
  r.impedance_force_gain = 0.01;  // refused with it: nothing of the request applies
  out = checkReconfigure(current_, hard_, r);
  EXPECT_FALSE(out.accepted);
  EXPECT_EQ(out.message,
            "max_joint_velocity = 0.6: above its start-up value 0.5, the hard limit (caps may "
            "only be lowered while running)");
  EXPECT_EQ(out.params.safety.max_joint_velocity, 0.5);
  EXPECT_EQ(out.params.impedance.force_gain, current_.impedance.force_gain);

  for (const char* cap : {"max_linear_speed", "max_angular_speed", "max_contact_force"}) {
    ControllerConfig up = request();
    up.*live(cap).member *= 1.01;
    out = checkReconfigure(current_, hard_, up);
    EXPECT_FALSE(out.accepted) << cap;
    EXPECT_EQ(out.message.rfind(std::string(cap) + " = ", 0), 0u) << out.message;
  }
}

TEST_F(Reconfigure, ZeroTurnsACapOffSoItIsRefusedUnlessTheCapWasOffAtStartUp) {
  ControllerConfig r = request();
  r.max_contact_force = 0.0;
  auto out = checkReconfigure(current_, hard_, r);
  EXPECT_FALSE(out.accepted);
  EXPECT_EQ(out.message.rfind("max_contact_force = 0 (off): above its start-up value 60", 0), 0u)
      << out.message;
  r.max_contact_force = 30.0;
  EXPECT_TRUE(checkReconfigure(current_, hard_, r).accepted);

  // The acceleration ramp is off at start-up: it may be turned on, and off again.
  r = request();
  r.max_joint_acceleration = 4.0;
  out = checkReconfigure(current_, hard_, r);
  ASSERT_TRUE(out.accepted) << out.message;
  current_ = out.params;
  r.max_joint_acceleration = 0.0;
  EXPECT_TRUE(checkReconfigure(current_, hard_, r).accepted);
}

TEST_F(Reconfigure, TheStartUpValidationRefusesAndNamesTheLiveParameter) {
  ControllerConfig r = request();
  r.impedance_linear_damping = 0.0;
  auto out = checkReconfigure(current_, hard_, r);
  EXPECT_FALSE(out.accepted);
  EXPECT_EQ(out.message, "impedance_linear_damping = 0: must be > 0");
  EXPECT_EQ(out.params.impedance.linear_damping, 100.0);

  r = request();
  r.impedance_default_stiffness_rx = -1.0;
  out = checkReconfigure(current_, hard_, r);
  EXPECT_EQ(out.message, "impedance_default_stiffness_rx = -1: must be >= 0");

  r = request();
  r.max_linear_speed = std::nan("");
  out = checkReconfigure(current_, hard_, r);
  EXPECT_FALSE(out.accepted);
  EXPECT_EQ(out.message, "max_linear_speed = nan: must be > 0");
}

}  // namespace
