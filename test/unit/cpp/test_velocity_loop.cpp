// The controllers on the joint-velocity loop a WAM runs behind jnt_vel_cmd (velocity_loop_plant.h:
// libbarrett's gains, the URDF's inertia, no position loop in the driver): pressing a stiff
// surface, holding still under a load the FT sensor does not see, and a push. Each behaviour is
// also run with the core's joint reference off, to show the plant is one where it matters.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "test_helpers.h"
#include "velocity_loop_plant.h"

using namespace obs_test;

namespace {

constexpr double kPeriod = 0.002;  // s, the driver's and the nodelet's period
// config/safety.yaml max_tool_speed: the safety monitor's cap on the tool speed
constexpr double kEnvelopeToolSpeed = 0.25;

struct Trace {
  std::vector<double> t, fz, commanded_speed, measured_speed;
  std::vector<Eigen::Vector3d> position;
  bool held = false;
};

// Runs the core on the plant. The wrench reaches the core as the supervisor gives it: low-passed
// at 25 Hz and one tick late (lockstep: the tick at t uses the wrench of t - 2 ms).
// push(t): force on the tool (base axes, the FT sensor sees it); load: joint torques it does not.
Trace run(VelocityLoopArm* arm, const oc::CommandSpec& cmd, double seconds, bool tracking,
          const std::function<Eigen::Vector3d(double)>& push, const Eigen::VectorXd& load) {
  auto kin = loadKinematics();
  oc::CoreParams params;
  if (tracking) params.tracking.position_gain = oc::kVelocityLoopPositionGain;
  oc::ControllerCore core(*kin, params, {});
  Inputs in;
  in.command = cmd;
  in.have_command = true;
  Trace trace;
  oc::Vector6d filtered = oc::Vector6d::Zero();
  const double alpha = kPeriod / (kPeriod + 1.0 / (2.0 * M_PI * 25.0));
  for (int k = 0; k * kPeriod < seconds; ++k) {
    const double t = k * kPeriod;
    in.q = arm->q();
    in.wrench = filtered;
    const oc::TickOutput out = core.tick(in.at(t));
    trace.held |= out.holding;
    const Eigen::Vector3d f = push(t);
    const double commanded = arm->toolVelocityOf(out.qdot).norm();  // at the tick's pose
    arm->step(out.qdot, kPeriod, f, load);
    filtered += alpha * (arm->wrench(f) - filtered);
    trace.t.push_back(t + kPeriod);
    trace.fz.push_back(arm->wrench(f)[2]);
    trace.commanded_speed.push_back(commanded);
    trace.measured_speed.push_back(arm->toolVelocity().norm());
    trace.position.push_back(arm->toolPose().translation());
  }
  return trace;
}

Eigen::Vector3d noPush(double) { return Eigen::Vector3d::Zero(); }

oc::CommandSpec pressCommand(double desired_fz) {
  oc::CommandSpec c = impedanceCommand(1, Eigen::Vector3d::Zero(), 0.0);
  c.wrench_servo_axes[2] = true;
  c.desired_wrench[2] = desired_fz;
  return c;
}

// A stiff plate perpendicular to the start pose's tool z, `gap` ahead of the tool origin.
void placePlate(VelocityLoopArm* arm, double gap) {
  const Eigen::Isometry3d start = arm->toolPose();
  arm->surface.normal = -start.linear().col(2);
  arm->surface.point = start.translation() - arm->surface.normal * gap;
  arm->surface.stiffness = 30000.0;  // N/m: wood on a stiff arm mount
  arm->surface.damping = 30.0;       // N s/m
}

double maxDrift(const Trace& trace, const Eigen::Vector3d& from) {
  double worst = 0.0;
  for (const auto& p : trace.position) worst = std::max(worst, (p - from).norm());
  return worst;
}

}  // namespace

TEST(VelocityLoop, PressingAStiffSurfaceReachesTheForceAndStaysThere) {
  VelocityLoopArm arm(OBS_URDF_PATH, workingConfiguration());
  placePlate(&arm, 0.01);
  const Trace trace = run(&arm, pressCommand(-5.0), 10.0, true, noPush, Eigen::VectorXd::Zero(7));
  EXPECT_FALSE(trace.held);
  // Within +-1 N of -5 N from 3 s on and to the end (the approach over 1 cm takes ~0.5 s at
  // the servo's 0.02 m/s; the impact of the arm's mass on the stiff plate peaks past -5 N first).
  double lo = INFINITY, hi = -INFINITY, peak = 0.0;
  for (size_t i = 0; i < trace.t.size(); ++i) {
    peak = std::min(peak, trace.fz[i]);
    if (trace.t[i] < 3.0) continue;
    lo = std::min(lo, trace.fz[i]);
    hi = std::max(hi, trace.fz[i]);
  }
  EXPECT_GE(lo, -6.0);
  EXPECT_LE(hi, -4.0);
  EXPECT_NEAR(trace.fz.back(), -5.0, 0.2);
  RecordProperty("impact_peak_fz", std::to_string(peak));
}

TEST(VelocityLoop, WithoutTheJointReferenceThePressStallsShortOfTheForce) {
  // The same press with the reference off: the loop presses with kp x the servo's small
  // commanded speed only, short of the force (on the position servo it was the driver's
  // integrated reference that built it).
  VelocityLoopArm arm(OBS_URDF_PATH, workingConfiguration());
  placePlate(&arm, 0.01);
  const Trace trace = run(&arm, pressCommand(-5.0), 10.0, false, noPush, Eigen::VectorXd::Zero(7));
  EXPECT_GT(trace.fz.back(), -4.0);
}

TEST(VelocityLoop, HoldingStillUnderAnUnmodelledLoadDriftsLessThanFiveMillimetres) {
  VelocityLoopArm arm(OBS_URDF_PATH, workingConfiguration());
  const Eigen::Vector3d start = arm.toolPose().translation();
  // 10 N down at the tool that the FT sensor does not see (a gravity-compensation error of
  // about 1 kg), and 0.3 N m on each wrist joint (cable drag)
  Eigen::VectorXd load = arm.torquesOf(Eigen::Vector3d(0.0, 0.0, -3.0));
  load.tail<3>().array() += 0.05;
  const oc::CommandSpec hold = impedanceCommand(1, Eigen::Vector3d::Zero(), 0.0);
  const Trace trace = run(&arm, hold, 11.0, true, noPush, load);
  EXPECT_FALSE(trace.held);
  // The load is there from the first tick: the loop gives way until the integral has taken it
  // up (the sag peaks at 12 mm after 0.2 s). From 1 s on the arm holds: over the next 10 s it
  // moves less than 5 mm from where it was at 1 s, and it ends within 1 mm of where it started.
  const size_t settled = static_cast<size_t>(1.0 / kPeriod);
  double sag = 0.0, drift = 0.0;
  for (size_t i = 0; i < trace.position.size(); ++i) {
    sag = std::max(sag, (trace.position[i] - start).norm());
    if (i >= settled) drift = std::max(drift, (trace.position[i] - trace.position[settled]).norm());
  }
  EXPECT_LT(sag, 0.02);
  EXPECT_LT(drift, 0.005);
  EXPECT_LT((trace.position.back() - start).norm(), 0.001);  // the integral holds the load
  RecordProperty("sag_m", std::to_string(sag));
  RecordProperty("drift_after_1s_m", std::to_string(drift));
}

TEST(VelocityLoop, WithoutTheJointReferenceTheLoadMovesTheHeldArm) {
  VelocityLoopArm arm(OBS_URDF_PATH, workingConfiguration());
  const Eigen::Vector3d start = arm.toolPose().translation();
  Eigen::VectorXd load = arm.torquesOf(Eigen::Vector3d(0.0, 0.0, -3.0));
  load.tail<3>().array() += 0.05;
  const oc::CommandSpec hold = impedanceCommand(1, Eigen::Vector3d::Zero(), 0.0);
  const Trace trace = run(&arm, hold, 11.0, false, noPush, load);
  // only the impedance's springs hold it, and they need an error to do so
  EXPECT_GT((trace.position.back() - start).norm(), 0.005);
  RecordProperty("offset_m", std::to_string((trace.position.back() - start).norm()));
  RecordProperty("max_drift_m", std::to_string(maxDrift(trace, start)));
}

TEST(VelocityLoop, AfterAPushTheCommandedToolSpeedStaysUnderTheEnvelopesCap) {
  // The drawer task's light push (config/scenarios/drawer_light.yaml: 30 N sideways, 10 N up,
  // 0.6 s) on a hand holding still.
  VelocityLoopArm arm(OBS_URDF_PATH, workingConfiguration());
  const Eigen::Vector3d start = arm.toolPose().translation();
  auto push = [](double t) {
    return t >= 1.0 && t < 1.6 ? Eigen::Vector3d(0.0, 30.0, 10.0) : Eigen::Vector3d::Zero();
  };
  const oc::CommandSpec hold = impedanceCommand(1, Eigen::Vector3d::Zero(), 0.0);
  const Trace trace = run(&arm, hold, 8.0, true, push, Eigen::VectorXd::Zero(7));
  EXPECT_FALSE(trace.held);
  // The push itself drives the arm faster than any cap (the loop gives way: ~0.5 m/s, as in the
  // simulator). From the moment that motion has died out after the push (the tool slower than
  // 2 cm/s), the way back is the controller's, and it stays under the envelope.
  double commanded = 0.0, after = 0.0, pushed = 0.0;
  bool settled = false;
  for (size_t i = 0; i < trace.t.size(); ++i) {
    commanded = std::max(commanded, trace.commanded_speed[i]);
    if (trace.t[i] < 1.6) pushed = std::max(pushed, trace.measured_speed[i]);
    if (trace.t[i] >= 1.6 && trace.measured_speed[i] < 0.02) settled = true;
    if (settled) after = std::max(after, trace.measured_speed[i]);
  }
  EXPECT_TRUE(settled);
  EXPECT_LE(commanded, kEnvelopeToolSpeed);
  EXPECT_LE(commanded, oc::SafetyParams().max_linear_speed + 1e-9);  // the controller's own cap
  EXPECT_LT(after, kEnvelopeToolSpeed);
  // and it comes to rest (the impedance's springs bring it back to where it held)
  EXPECT_LT(trace.measured_speed.back(), 0.005);
  EXPECT_LT((trace.position.back() - start).norm(), 0.01);
  RecordProperty("peak_commanded_tool_speed", std::to_string(commanded));
  RecordProperty("peak_tool_speed_during_push", std::to_string(pushed));
  RecordProperty("peak_tool_speed_on_the_way_back", std::to_string(after));
}

TEST(ReferenceTracking, ParametersAreCheckedAgainstTheChain) {
  oc::ReferenceTrackingParams p;
  EXPECT_EQ(oc::validateTracking(p, 7), "");  // off
  p.position_gain = oc::kVelocityLoopPositionGain;
  EXPECT_EQ(oc::validateTracking(p, 7), "");
  EXPECT_EQ(oc::validateTracking(p, 6),
            "reference_tracking/position_gain = [6, 6, 6, 6, 4, 6, 1]: must be a list of 6 "
            "numbers (one per joint)");
  p.max_error[5] = 0.0;
  EXPECT_EQ(oc::validateTracking(p, 7),
            "reference_tracking/max_error = [0.02, 0.02, 0.03, 0.03, 0.05, 0, 0.1]: joint 6 has a "
            "position gain, so it needs a max_error > 0");
  p.max_error = oc::ReferenceTrackingParams().max_error;
  p.integral_gain[0] = -1.0;
  EXPECT_EQ(oc::validateTracking(p, 7),
            "reference_tracking/integral_gain = [-1, 9, 9, 9, 4, 9, 0.25]: must be >= 0");
  p.integral_gain = oc::ReferenceTrackingParams().integral_gain;
  p.feedforward = 1.5;
  EXPECT_EQ(oc::validateTracking(p, 7),
            "reference_tracking/feedforward = 1.500000: must be in [0, 1]");
  oc::CoreParams core;
  core.tracking.position_gain = oc::kVelocityLoopPositionGain;
  core.tracking.max_integral.pop_back();  // validateParams checks the lists against each other
  EXPECT_NE(oc::validateParams(core).find("reference_tracking/max_integral"), std::string::npos);
  core.tracking.position_gain.clear();  // off: nothing else is read
  EXPECT_EQ(oc::validateParams(core), "");
}

TEST(ReferenceTracking, AHoldHoldsTheReferenceAndStaleJointStatesStopTheArm) {
  // On a velocity loop zeros do not hold the arm, so a hold sends the correction toward the
  // reference only (no controller's command), as a driver that integrates the stream holds its
  // reference while it gets zeros. Without fresh joint states it is zeros, and the reference
  // starts anew where the arm is when they return.
  auto kin = loadKinematics();
  oc::CoreParams params;
  params.tracking.position_gain = oc::kVelocityLoopPositionGain;
  oc::ControllerCore core(*kin, params, {});
  Inputs in;
  in.q = workingConfiguration();
  in.command = impedanceCommand(1, Eigen::Vector3d::Zero(), 0.0);
  in.have_command = true;
  double t = 0.0;
  for (; t < 0.5; t += kPeriod) {
    in.q[1] += 0.02 * kPeriod;  // a load the loop gives way to: the reference stays behind
    core.tick(in.at(t));
  }
  oc::CommandSpec hold;
  hold.sequence = 2;
  hold.type = oc::kHold;
  in.command = hold;
  const oc::TickOutput held = core.tick(in.at(t));
  EXPECT_TRUE(held.holding);
  const Eigen::VectorXd e = core.tracker().error();
  EXPECT_LT(e[1], 0.0);          // the arm is past the reference on J2
  EXPECT_LT(held.qdot[1], 0.0);  // and the hold brings it back
  EXPECT_LT(std::abs(held.qdot[1]), 0.5 + 1e-9);
  for (int i : {0, 2, 4, 6}) EXPECT_LT(std::abs(held.qdot[i]), 1e-3) << i;  // no other motion
  oc::TickInputs stale = in.at(t + 0.2);
  stale.joint_time = t;  // 0.2 s old
  const oc::TickOutput stopped = core.tick(stale);
  EXPECT_TRUE(stopped.holding);
  EXPECT_EQ(stopped.qdot.norm(), 0.0);
  EXPECT_FALSE(core.tracker().active());
  in.command = impedanceCommand(3, Eigen::Vector3d::Zero(), 0.0);
  const oc::TickOutput resumed = core.tick(in.at(t + 0.3));
  EXPECT_FALSE(resumed.holding);
  EXPECT_LT(resumed.qdot.norm(), 1e-9);  // at the anchor, with a fresh reference: no pull
  EXPECT_LT(core.tracker().error().norm(), 1e-12);
}

TEST(PositionServo, PressesAndHoldsWithoutTheReference) {
  // The simulator's other servo (the stream integrated into a position reference and tracked):
  // there the driver holds the pose and builds the force, which is why the reference is off
  // for it (config/controller.yaml).
  VelocityLoopGains position;
  position.position_servo = true;
  VelocityLoopArm pressing(OBS_URDF_PATH, workingConfiguration(), position);
  placePlate(&pressing, 0.01);
  const Trace press =
      run(&pressing, pressCommand(-5.0), 10.0, false, noPush, Eigen::VectorXd::Zero(7));
  for (size_t i = 0; i < press.t.size(); ++i)
    if (press.t[i] >= 3.0) ASSERT_NEAR(press.fz[i], -5.0, 1.0) << press.t[i];
  VelocityLoopArm holding(OBS_URDF_PATH, workingConfiguration(), position);
  const Eigen::Vector3d start = holding.toolPose().translation();
  Eigen::VectorXd load = holding.torquesOf(Eigen::Vector3d(0.0, 0.0, -3.0));
  load.tail<3>().array() += 0.05;
  const Trace hold =
      run(&holding, impedanceCommand(1, Eigen::Vector3d::Zero(), 0.0), 11.0, false, noPush, load);
  EXPECT_LT(maxDrift(hold, start), 0.01);  // its stiffness's deflection: 5.5 mm
}
