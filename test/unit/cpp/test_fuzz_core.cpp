// Fuzzing the controller core (fixed seed, deterministic): random and malformed commands, joint
// states, wrenches, ball detections and camera intrinsics, tick after tick. Whatever comes in,
// every output is finite, within the joint velocity limit, zero while holding, and a hold always
// says why.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "test_helpers.h"

using namespace obs_test;

namespace {

struct Fuzzer {
  std::mt19937 rng{8};
  double uniform(double lo, double hi) {
    return std::uniform_real_distribution<double>(lo, hi)(rng);
  }
  bool chance(double p) { return uniform(0.0, 1.0) < p; }
  // Mostly plausible values, sometimes extreme or non-finite ones.
  double value(double scale) {
    static const double specials[] = {0.0, -0.0, 1e-308, 1e308, -1e308, NAN, INFINITY, -INFINITY};
    if (chance(0.1)) return specials[std::uniform_int_distribution<int>(0, 7)(rng)];
    return uniform(-scale, scale);
  }
  std::string text() {
    static const char* options[] = {"", "pregrasp", "no_such_view", "\xff\xfe", "a b"};
    return options[std::uniform_int_distribution<int>(0, 4)(rng)];
  }
  oc::CommandSpec command(uint32_t sequence) {
    oc::CommandSpec c;
    c.sequence = chance(0.2) ? sequence - 1 : sequence;
    c.controller = text();
    c.type = chance(0.1) ? std::uniform_int_distribution<int>(-3, 250)(rng)
                         : std::uniform_int_distribution<int>(0, 3)(rng);
    c.target_view = text();
    c.servo_gain = value(2.0);
    for (int i = 0; i < 3; ++i) c.motion_direction[i] = value(1.0);
    if (chance(0.5) && c.motion_direction.allFinite() && c.motion_direction.norm() > 1e-6)
      c.motion_direction.normalize();
    c.speed = value(0.2);
    for (int i = 0; i < 6; ++i) {
      c.desired_wrench[i] = value(30.0);
      c.wrench_servo_axes[i] = chance(0.3);
      c.stiffness[i] = value(500.0);
    }
    c.hand_inflation = value(1.5);
    c.center_on_ball = chance(0.5);     // impedance: follows the random detections
    c.center_on_contact = chance(0.5);  // impedance: centres on the random wrench's torque
    return c;
  }
};

}  // namespace

TEST(FuzzCore, AnyInputSequenceGivesFiniteLimitedOutputs) {
  auto kin = loadKinematics();
  oc::CoreParams params;
  params.safety.max_contact_force = 60.0;  // the shipped configuration: the guard is on
  params.safety.workspace_min = Eigen::Vector3d(-0.17, -0.97, -0.32);  // and the workspace box
  params.safety.workspace_max = Eigen::Vector3d(1.27, 0.97, 1.37);
  oc::ControllerCore core(*kin, params, {});
  Fuzzer f;
  Eigen::VectorXd q = workingConfiguration();
  oc::Vector6d wrench = oc::Vector6d::Zero();
  oc::CommandSpec command;
  oc::BallDetectionSet balls;
  oc::CameraIntrinsics camera;
  const double limit = params.safety.max_joint_velocity;
  double now = 0.0;
  int moving_ticks = 0;
  for (int k = 0; k < 20000; ++k) {
    now += f.chance(0.02) ? f.uniform(0.0, 3.0) : 0.002;
    if (f.chance(0.01)) {
      // half malformed, half valid impedance commands with random (finite) magnitudes
      const uint32_t sequence = k / 50 + 1;
      command = f.chance(0.5) ? f.command(sequence)
                              : impedanceCommand(sequence,
                                                 Eigen::Vector3d(f.uniform(-1, 1), f.uniform(-1, 1),
                                                                 f.uniform(-1, 1))
                                                     .normalized(),
                                                 f.uniform(0.0, 0.5));
    }
    if (f.chance(0.3)) {
      // joint states: mostly a small random walk, sometimes far outside the limits or NaN
      for (int i = 0; i < q.size(); ++i) q[i] += f.uniform(-0.01, 0.01);
      if (f.chance(0.02)) q[f.rng() % q.size()] = f.value(10.0);
      if (!q.allFinite()) q = workingConfiguration();  // the node rejects those (gtest above)
    }
    for (int i = 0; i < 6; ++i) wrench[i] = f.chance(0.05) ? f.value(200.0) : f.uniform(-5, 5);
    if (f.chance(0.05)) {
      balls.time = now - f.uniform(0.0, 1.0);
      balls.balls.assign(f.rng() % 4, oc::BallObservation{});
      for (auto& b : balls.balls) {
        b.u = f.value(700.0), b.v = f.value(500.0), b.radius_px = f.value(80.0);
        b.p_camera = Eigen::Vector3d(f.value(1.0), f.value(1.0), f.value(2.0));
      }
    }
    if (f.chance(0.01)) {
      camera.fx = f.value(600.0), camera.fy = f.value(600.0);
      camera.cx = f.value(320.0), camera.cy = f.value(240.0);
      camera.width = static_cast<int>(f.uniform(-10, 1000)), camera.height = 480;
    }
    oc::TickInputs in;
    in.now = now;
    in.q = &q;
    in.joint_time = f.chance(0.05) ? now - f.uniform(0.0, 1.0) : now;
    // the node passes only finite wrenches (it rejects the others); staleness is random here
    if (wrench.allFinite() && f.chance(0.97)) {
      in.wrench = &wrench;
      in.wrench_time = f.chance(0.05) ? now - f.uniform(0.0, 1.0) : now;
    }
    in.command = &command;
    in.command_time = f.chance(0.02) ? now - f.uniform(0.0, 5.0) : now;
    in.balls = &balls;
    in.camera = camera.valid() ? &camera : nullptr;
    const oc::TickOutput out = core.tick(in);
    ASSERT_EQ(out.qdot.size(), q.size()) << "tick " << k;
    ASSERT_TRUE(out.qdot.allFinite()) << "tick " << k;
    ASSERT_LE(out.qdot.cwiseAbs().maxCoeff(), limit + 1e-9) << "tick " << k;
    ASSERT_TRUE(std::isfinite(out.hand_inflation)) << "tick " << k;
    if (out.holding) {
      ASSERT_EQ(out.qdot.norm(), 0.0) << "tick " << k;
      ASSERT_FALSE(out.hold_reason.empty()) << "tick " << k;
    } else {
      ++moving_ticks;
    }
  }
  // The sequence must exercise running controllers too, not only holds.
  EXPECT_GT(moving_ticks, 100);
  std::printf("fuzz: %d of 20000 ticks ran a controller\n", moving_ticks);
}
