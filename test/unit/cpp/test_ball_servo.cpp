// Ball servo: the tool turns to point down, descends, centres over the closest ball, and stops
// descending on contact (force guard).
#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "ibvs_scene.h"
#include "test_helpers.h"

using namespace obs_test;

namespace {

oc::CommandSpec ballCommand(double speed) {
  oc::CommandSpec c;
  c.sequence = 1;
  c.controller = "ball_servo";
  c.type = oc::kBallServo;
  c.speed = speed;
  return c;
}

// A detector that sees balls (base frame) through the simulated camera.
oc::BallDetectionSet detect(const std::vector<Eigen::Vector3d>& balls_base,
                            const Eigen::Isometry3d& T_base_camera, double now, bool with_depth) {
  const oc::CameraIntrinsics c = testCamera();
  oc::BallDetectionSet set;
  set.time = now;
  for (const auto& b : balls_base) {
    const Eigen::Vector3d p = T_base_camera.inverse() * b;
    if (p.z() <= 0.05) continue;
    oc::BallObservation o;
    o.u = c.fx * p.x() / p.z() + c.cx;
    o.v = c.fy * p.y() / p.z() + c.cy;
    o.radius_px = c.fx * 0.0335 / p.z();
    if (o.u < 0 || o.v < 0 || o.u >= c.width || o.v >= c.height) continue;
    if (with_depth) o.p_camera = p;
    set.balls.push_back(o);
  }
  return set;
}

struct BallRun {
  Eigen::Isometry3d end;
  Eigen::Vector3d near_ball, far_ball;
  double final_offset = INFINITY;  // horizontal distance of the tool origin from the near ball
  double far_offset = INFINITY;    // ... from the far ball
};

// Environment force on the tool (base frame) at a tool position, given the near ball.
using ContactForce = std::function<Eigen::Vector3d(const Eigen::Vector3d&, const Eigen::Vector3d&)>;

// Tool tilted ~17 degrees from pointing down, over the drawer.
Eigen::VectorXd ballStart() {
  Eigen::VectorXd q(7);
  q << 0.0, 0.6, 0.0, 1.9, 0.0, 0.3, 0.0;
  return q;
}

BallRun run(bool with_depth, double floor_z,
            const Eigen::Vector3d& target_offset = Eigen::Vector3d::Zero(),
            double visible_until = INFINITY, const ContactForce& contact = {}, double seconds = 6.0,
            const oc::CoreParams& params = oc::CoreParams(), bool far_seen = true) {
  auto kin = loadKinematics();
  oc::ControllerCore core(*kin, params, {});
  Inputs in;
  in.q = ballStart();
  in.command = ballCommand(0.03);
  in.command.target_offset = target_offset;
  in.have_command = true;
  const Eigen::Isometry3d start = kin->toolPose(in.q);
  // Balls placed around where the (offset) servo aims from the start: the near one is nearest.
  Eigen::Vector3d aim = start.translation();
  aim.head<2>() -= (start.linear() * target_offset).head<2>();
  const Eigen::Vector3d near_ball = aim + Eigen::Vector3d(0.06, -0.04, -0.45);
  const Eigen::Vector3d far_ball = aim + Eigen::Vector3d(-0.10, 0.12, -0.45);
  const oc::CameraIntrinsics camera = testCamera();
  BallRun r;
  const double dt = 0.002;
  for (int k = 0; k * dt < seconds; ++k) {
    const Eigen::Isometry3d tool = kin->toolPose(in.q);
    // floor contact: a spring pushing the tool up (environment force on the tool, tool frame)
    const double depth = floor_z - tool.translation().z();
    Eigen::Vector3d force = Eigen::Vector3d::Zero();
    if (depth > 0) force.z() = 3000 * depth;
    if (contact) force += contact(tool.translation(), near_ball);
    in.wrench.setZero();
    in.wrench.head<3>() = tool.linear().transpose() * force;
    oc::BallDetectionSet balls = detect(far_seen ? std::vector<Eigen::Vector3d>{near_ball, far_ball}
                                                 : std::vector<Eigen::Vector3d>{near_ball},
                                        kin->cameraPose(in.q), k * dt, with_depth);
    if (k * dt > visible_until) balls.balls.clear();  // e.g. swung out of the camera's view
    oc::TickInputs ti = in.at(k * dt);
    ti.balls = &balls;
    ti.camera = &camera;
    const oc::TickOutput out = core.tick(ti);
    EXPECT_FALSE(out.holding) << out.hold_reason;
    if (out.holding) break;
    in.q += out.qdot * dt;
  }
  r.end = kin->toolPose(in.q);
  r.near_ball = near_ball;
  r.far_ball = far_ball;
  const Eigen::Vector3d aimed = r.end.translation() - r.end.linear() * target_offset;
  r.final_offset = (aimed - near_ball).head<2>().norm();
  r.far_offset = (aimed - far_ball).head<2>().norm();
  return r;
}

// Servoes on one ball at `ball_offset` from the start tool position (base frame), detected in
// 3-D every tick, for `seconds`; calls on_tick(tool position, ball) after each tick.
// Servoes from joint pose `start_q` on one ball at `ball_offset` from the start tool position
// (base frame), detected in 3-D every tick, for `seconds`, with the command's target_offset;
// calls on_tick(tool pose, ball) after each tick; returns the final tool pose.
template <typename OnTick>
Eigen::Isometry3d servoOnOneBallFrom(const Eigen::VectorXd& start_q,
                                     const Eigen::Vector3d& target_offset,
                                     const Eigen::Vector3d& ball_offset, double seconds,
                                     const oc::CoreParams& params, OnTick on_tick) {
  auto kin = loadKinematics();
  oc::ControllerCore core(*kin, params, {});
  Inputs in;
  in.q = start_q;
  in.command = ballCommand(0.05);
  in.command.target_offset = target_offset;
  in.have_command = true;
  const Eigen::Vector3d ball = kin->toolPose(in.q).translation() + ball_offset;
  const oc::CameraIntrinsics camera = testCamera();
  oc::BallDetectionSet seen;
  seen.balls.resize(1);
  for (int k = 0; k * 0.002 < seconds; ++k) {
    oc::TickInputs ti = in.at(k * 0.002);
    seen.time = k * 0.002;
    seen.balls[0].p_camera = kin->cameraPose(in.q).inverse() * ball;
    ti.balls = &seen;
    ti.camera = &camera;
    const oc::TickOutput out = core.tick(ti);
    EXPECT_FALSE(out.holding) << out.hold_reason;
    if (out.holding) break;
    in.q += out.qdot * 0.002;
    on_tick(kin->toolPose(in.q), ball);
  }
  return kin->toolPose(in.q);
}

// The same from ballStart(), centred over the ball; on_tick(tool position, ball).
template <typename OnTick>
void servoOnOneBall(const Eigen::Vector3d& ball_offset, double seconds, OnTick on_tick) {
  servoOnOneBallFrom(ballStart(), Eigen::Vector3d::Zero(), ball_offset, seconds, oc::CoreParams(),
                     [&](const Eigen::Isometry3d& tool, const Eigen::Vector3d& ball) {
                       on_tick(tool.translation(), ball);
                     });
}

// Ticks the core with no ball in view for `seconds` (2 ms ticks); on_tick(k) after tick k.
template <typename OnTick>
void tickWithNoBall(oc::ControllerCore& core, Inputs& in, double seconds, OnTick on_tick) {
  const oc::CameraIntrinsics camera = testCamera();
  const oc::BallDetectionSet none;
  for (int k = 0; k * 0.002 < seconds; ++k) {
    oc::TickInputs ti = in.at(k * 0.002);
    ti.balls = &none;
    ti.camera = &camera;
    const oc::TickOutput out = core.tick(ti);
    ASSERT_FALSE(out.holding) << out.hold_reason;
    in.q += out.qdot * 0.002;
    on_tick(k);
  }
}

}  // namespace

TEST(BallServo, PointsDownDescendsAndCentresOverTheClosestBall) {
  const BallRun r = run(true, -10.0);
  EXPECT_LT(r.final_offset, 5e-3);  // over the near ball, not the far one
  EXPECT_GT(r.end.linear().col(2).dot(Eigen::Vector3d(0, 0, -1)), std::cos(0.02));
}

TEST(BallServo, DepthFromApparentRadiusWhenTheDetectorHasNoDepth) {
  const BallRun r = run(false, -10.0);
  EXPECT_LT(r.final_offset, 5e-3);
}

TEST(BallServo, ForceGuardStopsTheDescentOnContact) {
  auto kin = loadKinematics();
  const double start_z = kin->toolPose(ballStart()).translation().z();
  const double floor_z = start_z - 0.10;
  const BallRun r = run(true, floor_z);
  // pressed in only as far as the guard force allows (8 N / 3000 N/m ~ 2.7 mm) plus one tick
  EXPECT_GT(r.end.translation().z(), floor_z - 0.004);
  EXPECT_LT(r.end.translation().z(), floor_z + 0.001);
}

// A shelf 0.1 m below the start over the near ball only (the hand landing on the cabinet, say):
// a spring pushing the tool up while it is within 8 cm of that ball, horizontally.
Eigen::Vector3d shelfOverTheNearBall(const Eigen::Vector3d& tool, const Eigen::Vector3d& near,
                                     double shelf_z) {
  const double depth = shelf_z - tool.z();
  if (depth <= 0 || (tool - near).head<2>().norm() > 0.08) return Eigen::Vector3d::Zero();
  return Eigen::Vector3d(0, 0, 3000 * depth);
}

TEST(BallServo, GuardedOverTheTargetForBlockedAfterItServoesOnTheOtherBall) {
  auto kin = loadKinematics();
  const double shelf_z = kin->toolPose(ballStart()).translation().z() - 0.10;
  const ContactForce shelf = [&](const Eigen::Vector3d& tool, const Eigen::Vector3d& near) {
    return shelfOverTheNearBall(tool, near, shelf_z);
  };
  const BallRun r = run(true, -10.0, Eigen::Vector3d::Zero(), INFINITY, shelf, 15.0);
  EXPECT_LT(r.far_offset, 5e-3);  // gave the near ball up and went over the far one
  EXPECT_LT(r.end.translation().z(), shelf_z - 0.05);  // and descended there
  // Without the rule (blocked_after beyond the run) it stays on the shelf over the near ball.
  oc::CoreParams never;
  never.ball.blocked_after = 100.0;
  const BallRun stuck = run(true, -10.0, Eigen::Vector3d::Zero(), INFINITY, shelf, 15.0, never);
  EXPECT_LT(stuck.final_offset, 0.03);
  EXPECT_GT(stuck.end.translation().z(), shelf_z - 0.01);
}

TEST(BallServo, HavingGivenUpTheOnlyBallItRisesToTheSearchHeight) {
  // The only ball in view, a shelf 0.1 m above it (below approach_height): it comes down onto the
  // shelf, gives the ball up, and rises to search_height above it (where the camera sees more of
  // the drawer), with no descent while no ball is servoed on.
  auto kin = loadKinematics();
  const double ball_z = kin->toolPose(ballStart()).translation().z() - 0.45;  // as in run()
  const ContactForce shelf = [&](const Eigen::Vector3d& tool, const Eigen::Vector3d& near) {
    return shelfOverTheNearBall(tool, near, ball_z + 0.10);
  };
  const BallRun r =
      run(true, -10.0, Eigen::Vector3d::Zero(), INFINITY, shelf, 25.0, oc::CoreParams(), false);
  const oc::BallServoParams defaults;
  EXPECT_NEAR(r.end.translation().z() - r.near_ball.z(), defaults.search_height, 0.01);
}

TEST(BallServo, ABallLostFromViewIsServoedOnForTargetMemoryThenItRisesToSearch) {
  // The near ball leaves the view after 3 s (hidden under the hand, say): for target_memory the
  // servo stays on where it was seen and keeps descending over it (0.03 m/s); then, with no ball
  // remembered, the tool rises to search_height above it, and no higher.
  const oc::BallServoParams defaults;
  const double lost_at = 3.0;
  const BallRun at_loss =
      run(true, -10.0, Eigen::Vector3d::Zero(), INFINITY, {}, lost_at, oc::CoreParams(), false);
  const BallRun remembered = run(true, -10.0, Eigen::Vector3d::Zero(), lost_at, {},
                                 lost_at + defaults.target_memory - 0.5, oc::CoreParams(), false);
  EXPECT_LT(remembered.end.translation().z(), at_loss.end.translation().z() - 0.1);
  // (without the sweep along the plate, which would then take it sideways: a test below)
  oc::CoreParams no_sweep;
  no_sweep.ball.search_sweep = 0.0;
  const BallRun searched = run(true, -10.0, Eigen::Vector3d::Zero(), lost_at, {},
                               lost_at + defaults.target_memory + 12.0, no_sweep, false);
  EXPECT_NEAR(searched.end.translation().z() - searched.near_ball.z(), defaults.search_height,
              0.01);
  EXPECT_LT(searched.final_offset, remembered.final_offset + 0.01);  // no sideways drift
}

TEST(BallServo, GuardedItBacksOffAlongTheContactForce) {
  // A 40 N sideways push on the tool (a wall): over 1 s it moves along the push by up to
  // `speed` x 1 s (the back-off's cap: 3 cm) more than the servo alone takes it; 1.9 cm measured.
  const ContactForce wall = [](const Eigen::Vector3d&, const Eigen::Vector3d&) {
    return Eigen::Vector3d(0.0, 40.0, 0.0);
  };
  oc::CoreParams no_blocking;
  no_blocking.ball.blocked_after = 100.0;
  const BallRun free = run(true, -10.0, Eigen::Vector3d::Zero(), INFINITY, {}, 1.0, no_blocking);
  const BallRun pushed =
      run(true, -10.0, Eigen::Vector3d::Zero(), INFINITY, wall, 1.0, no_blocking);
  EXPECT_GT(pushed.end.translation().y() - free.end.translation().y(), 0.015);
}

TEST(BallServo, TargetOffsetPutsTheToolBesideTheBallAlongToolX) {
  // The soft hand's pick-up: tool origin 0.12 m behind the ball, palm side (tool x) toward it.
  const Eigen::Vector3d behind(-0.12, 0.0, 0.0);
  const BallRun r = run(true, -10.0, behind);
  EXPECT_LT(r.final_offset, 5e-3);  // still servoed on the near ball, now offset
  const Eigen::Vector3d x_tool = r.end.linear().col(0);
  EXPECT_GT(r.end.linear().col(2).dot(Eigen::Vector3d(0, 0, -1)), std::cos(0.02));
  const Eigen::Vector3d tool_to_ball = r.near_ball - r.end.translation();
  EXPECT_NEAR(tool_to_ball.head<2>().norm(), 0.12, 5e-3);
  EXPECT_GT(tool_to_ball.head<2>().normalized().dot(x_tool.head<2>().normalized()), 0.99);
}

TEST(BallServo, WithATargetOffsetItTakesTheBallForemostAlongTheSlide) {
  // Tool 0.3 m up pointing down, palm side (tool x) along base +x, 0.13 m behind its ball. Ball B
  // lies where the offset tool aims, ball A 12 cm farther along +x (nearer the front plate) and
  // 5 cm aside: sliding B toward the plate would push it into A. Foremost: A; the paper's
  // closest ball (foremost_along_offset false): B. Without an offset: the closest, B.
  oc::RobotState state;
  state.tool.translation() = Eigen::Vector3d(0.0, 0.0, 0.3);
  state.tool.linear() << 1, 0, 0, 0, -1, 0, 0, 0, -1;  // columns x, y, z: z down
  state.camera = state.tool;
  const Eigen::Vector3d ball_a(0.25, 0.05, 0.0), ball_b(0.13, 0.0, 0.0);
  oc::BallDetectionSet seen;
  for (const auto& p : {ball_b, ball_a}) {
    oc::BallObservation o;
    o.p_camera = state.camera.inverse() * p;
    seen.balls.push_back(o);
  }
  oc::CommandSpec cmd = ballCommand(0.05);
  cmd.target_offset = Eigen::Vector3d(-0.13, 0.0, 0.0);
  const auto choice = [&](bool foremost, const oc::CommandSpec& c) {
    oc::BallServoParams params;
    params.foremost_along_offset = foremost;
    oc::BallServoController servo(params, oc::ImpedanceParams());
    servo.activate(c);
    Eigen::Vector3d p = Eigen::Vector3d::Constant(NAN);
    EXPECT_TRUE(servo.closestBall(state, seen, nullptr, 0.0, &p));
    return p;
  };
  EXPECT_TRUE(choice(true, cmd).isApprox(ball_a, 1e-9));
  EXPECT_TRUE(choice(false, cmd).isApprox(ball_b, 1e-9));
  EXPECT_TRUE(choice(true, ballCommand(0.05)).isApprox(ball_b, 1e-9));  // no offset: closest
}

TEST(BallServo, ServoesOnTheLastBallSeenAndDescendsOnlyOverIt) {
  // Balls seen only for the first 0.2 s: the servo still gets over the remembered one.
  auto kin = loadKinematics();
  const double start_z = kin->toolPose(ballStart()).translation().z();
  const BallRun r = run(true, -10.0, Eigen::Vector3d::Zero(), 0.2);
  EXPECT_LT(r.final_offset, 5e-3);
  EXPECT_LT(r.end.translation().z(), start_z - 0.05);  // descended once over it
}

TEST(BallServo, ComesToTheApproachHeightWhileOffTargetAndDescendsOnlyOverIt) {
  // A ball 0.2 m to the side and 0.45 m down: the tool comes down to approach_height above it
  // while centring, not below it, then descends once within descend_within.
  const oc::BallServoParams defaults;
  double lowest_off_target = INFINITY, lowest = INFINITY, min_error = INFINITY;
  double height_on_arrival = NAN;  // above the ball, when first within descend_within
  servoOnOneBall(Eigen::Vector3d(0.2, 0.0, -0.45), 12.0,
                 [&](const Eigen::Vector3d& p, const Eigen::Vector3d& ball) {
                   const double error = (p - ball).head<2>().norm();
                   const double height = p.z() - ball.z();
                   min_error = std::min(min_error, error);
                   if (std::isnan(height_on_arrival) && error <= defaults.descend_within)
                     height_on_arrival = height;
                   lowest = std::min(lowest, height);
                   if (error > defaults.descend_within + 0.005)
                     lowest_off_target = std::min(lowest_off_target, height);
                 });
  EXPECT_LT(min_error, 5e-3);
  EXPECT_LT(height_on_arrival, 0.45 - 0.1);  // came down while centring, from 0.45 m above
  EXPECT_GT(lowest_off_target, defaults.approach_height - 0.01);
  EXPECT_LT(lowest, defaults.approach_height - 0.1);  // descended once over it
}

TEST(BallServo, LowInTheDrawerAndOffTargetItRisesBeforeMovingSideways) {
  // A ball 0.2 m to the side at the tool's height minus 0.1 m (after a lift, say): no horizontal
  // motion until the tool is back within approach_band of approach_height, then it centres.
  const oc::BallServoParams defaults;
  const Eigen::Vector3d start = loadKinematics()->toolPose(ballStart()).translation();
  double sideways_while_low = 0.0, min_error = INFINITY;
  bool risen = false;  // once within approach_band of approach_height
  servoOnOneBall(
      Eigen::Vector3d(0.2, 0.0, -0.1), 10.0,
      [&](const Eigen::Vector3d& p, const Eigen::Vector3d& ball) {
        min_error = std::min(min_error, (p - ball).head<2>().norm());
        risen = risen || p.z() - ball.z() >= defaults.approach_height - defaults.approach_band;
        if (!risen) sideways_while_low = std::max(sideways_while_low, (p - start).head<2>().norm());
      });
  // turning the tool to point down moves the tool origin a few centimetres by itself
  EXPECT_LT(sideways_while_low, 0.04);
  EXPECT_LT(min_error, 5e-3);
}

TEST(BallServo, NoBallNoDescent) {
  auto kin = loadKinematics();
  oc::ControllerCore core(*kin, oc::CoreParams(), {});
  Inputs in;
  in.q = ballStart();
  in.command = ballCommand(0.05);
  in.have_command = true;
  const double start_z = kin->toolPose(in.q).translation().z();
  tickWithNoBall(core, in, 2.0, [](int) {});
  // turning to point down moves the tool origin a little; a blind descent would be 0.1 m
  EXPECT_NEAR(kin->toolPose(in.q).translation().z(), start_z, 0.02);
}

TEST(BallServo, HavingSeenNoBallItMovesAlongWhereTheCameraLookedBySearchForward) {
  // The top-down state can come with the camera still looking obliquely at the drawer from in
  // front of it, the balls out of view: the tool goes where the camera looked, then holds.
  auto kin = loadKinematics();
  oc::ControllerCore core(*kin, oc::CoreParams(), {});
  Inputs in;
  in.q = ballStart();
  in.q[5] = 1.0;  // camera tilted well away from straight down
  in.command = ballCommand(0.05);
  in.have_command = true;
  const Eigen::Isometry3d start = kin->toolPose(in.q);
  Eigen::Vector3d look = kin->cameraPose(in.q).linear().col(2);
  look.z() = 0.0;
  ASSERT_GT(look.norm(), 0.3) << "the test's start pose must look obliquely";
  look.normalize();
  Eigen::Vector3d at_8s = Eigen::Vector3d::Zero();
  tickWithNoBall(core, in, 10.0, [&](int k) {
    if (k == 4000) at_8s = kin->toolPose(in.q).translation();
  });
  const Eigen::Vector3d moved = kin->toolPose(in.q).translation() - start.translation();
  const double search_forward = oc::BallServoParams().search_forward;
  EXPECT_NEAR(moved.head<2>().dot(look.head<2>()), search_forward, 0.03);
  EXPECT_LT((moved.head<2>() - search_forward * look.head<2>()).norm(), 0.04);  // not sideways
  EXPECT_LT(std::abs(moved.z()), 0.03);                                         // no descent
  EXPECT_LT((kin->toolPose(in.q).translation() - at_8s).norm(), 0.005);         // and then it holds
}

namespace {

// Places the other ball from the start tool pose and the near ball (base frame).
using PlaceBall = std::function<Eigen::Vector3d(const Eigen::Isometry3d&, const Eigen::Vector3d&)>;

// The near ball (with other_seen_first, the other one too) in view for `seen_for` s; then the
// near one is gone (lifted out) and the other is detected only with the tool within 0.05 m of it
// horizontally (out of view, occluded by the fingers, anywhere else). Returns the tool's final
// horizontal distance from the other ball.
double otherBallOffsetAfterTheNearBallIsGone(const oc::CoreParams& params, double seconds,
                                             const PlaceBall& place_other, bool other_seen_first,
                                             double seen_for = 3.0) {
  auto kin = loadKinematics();
  oc::ControllerCore core(*kin, params, {});
  Inputs in;
  in.q = ballStart();
  in.command = ballCommand(0.03);
  in.have_command = true;
  const Eigen::Isometry3d start = kin->toolPose(in.q);
  const Eigen::Vector3d near_ball = start.translation() + Eigen::Vector3d(0.06, -0.04, -0.45);
  const Eigen::Vector3d other = place_other(start, near_ball);
  const oc::CameraIntrinsics camera = testCamera();
  for (int k = 0; k * 0.002 < seconds; ++k) {
    const double now = k * 0.002;
    const Eigen::Vector3d tool = kin->toolPose(in.q).translation();
    std::vector<Eigen::Vector3d> visible;
    if (now < seen_for)
      visible = other_seen_first ? std::vector<Eigen::Vector3d>{near_ball, other}
                                 : std::vector<Eigen::Vector3d>{near_ball};
    else if ((tool - other).head<2>().norm() < 0.05)
      visible = {other};
    const oc::BallDetectionSet balls = detect(visible, kin->cameraPose(in.q), now, true);
    oc::TickInputs ti = in.at(now);
    ti.balls = &balls;
    ti.camera = &camera;
    const oc::TickOutput out = core.tick(ti);
    EXPECT_FALSE(out.holding) << out.hold_reason;
    if (out.holding) break;
    in.q += out.qdot * 0.002;
  }
  return (kin->toolPose(in.q).translation() - other).head<2>().norm();
}

// Both balls seen at first, the far one 0.16 m along base -x and +y from the near one.
double farOffsetAfterTheNearBallIsGone(const oc::CoreParams& params, double seconds,
                                       double seen_for = 3.0) {
  const PlaceBall far = [](const Eigen::Isometry3d& start, const Eigen::Vector3d&) {
    return Eigen::Vector3d(start.translation() + Eigen::Vector3d(-0.10, 0.12, -0.45));
  };
  return otherBallOffsetAfterTheNearBallIsGone(params, seconds, far, true, seen_for);
}

}  // namespace

TEST(BallServo, TheTargetGoneItLooksWhereItHadSeenAnotherBall) {
  // With seen_memory the servo goes over the far ball it saw at the start, sees it there and
  // servoes on it; without, it waits at the search height over the near ball's place.
  EXPECT_LT(farOffsetAfterTheNearBallIsGone(oc::CoreParams(), 30.0), 0.01);
  // (the sweep along the plate off in the counterfactuals: it could find the far ball too)
  oc::CoreParams forgetful;
  forgetful.ball.seen_memory = 0.0;
  forgetful.ball.search_sweep = 0.0;
  EXPECT_GT(farOffsetAfterTheNearBallIsGone(forgetful, 30.0), 0.1);
  // Seen only in the first 0.1 s, with the tool still ~17 degrees off pointing down: remembered
  // within the default seen_max_tilt, not within 0.05 rad.
  EXPECT_LT(farOffsetAfterTheNearBallIsGone(oc::CoreParams(), 30.0, 0.1), 0.01);
  oc::CoreParams straight_down_only;
  straight_down_only.ball.seen_max_tilt = 0.05;
  straight_down_only.ball.search_sweep = 0.0;
  EXPECT_GT(farOffsetAfterTheNearBallIsGone(straight_down_only, 30.0, 0.1), 0.1);
}

namespace {

// The other ball, never seen, `along_plate` m from the near one along the front plate
// (perpendicular to the tool's starting heading).
double hiddenBallOffsetAfterTheTargetIsGone(const oc::CoreParams& params, double along_plate,
                                            double seconds) {
  const PlaceBall beside = [along_plate](const Eigen::Isometry3d& start,
                                         const Eigen::Vector3d& near_ball) {
    Eigen::Vector3d facing = start.linear().col(0);
    facing.z() = 0.0;
    const Eigen::Vector3d along = Eigen::Vector3d(0.0, 0.0, -1.0).cross(facing.normalized());
    return Eigen::Vector3d(near_ball + along_plate * along);
  };
  return otherBallOffsetAfterTheNearBallIsGone(params, seconds, beside, false);
}

}  // namespace

TEST(BallServo, WithNothingLeftToLookAtItSweepsAlongThePlate) {
  // Having lost every ball it saw, the servo sweeps at the search height along the plate, to
  // either side of the last ball's place, finds the one that was never in view and servoes on
  // it; without the sweep it holds over the last ball's place (ball seeds 2 and 3:
  // 60-90 s with no ball in view).
  const oc::CoreParams shipped;
  for (const double along : {0.12, -0.24}) {
    EXPECT_LT(hiddenBallOffsetAfterTheTargetIsGone(shipped, along, 60.0), 0.01) << along;
  }
  oc::CoreParams no_sweep;
  no_sweep.ball.search_sweep = 0.0;
  EXPECT_GT(hiddenBallOffsetAfterTheTargetIsGone(no_sweep, -0.24, 60.0), 0.1);
}

namespace {

// Horizontal heading of the tool's x axis (rad, base frame).
double heading(const Eigen::Isometry3d& tool) {
  return std::atan2(tool.linear()(1, 0), tool.linear()(0, 0));
}

}  // namespace

namespace {

// Worst heading change (rad) while servoing 8 s over a ball at `offset` from the start tool
// position, 0.13 m behind it as in the ball task; *aim_error: the aimed point's final horizontal
// distance from the ball.
double worstTurn(const Eigen::VectorXd& start_q, const Eigen::Vector3d& offset,
                 const oc::CoreParams& params, double* aim_error) {
  const Eigen::Vector3d behind(-0.13, 0.0, 0.0);
  const double start = heading(loadKinematics()->toolPose(start_q));
  double worst = 0.0;
  Eigen::Vector3d ball = Eigen::Vector3d::Zero();
  const Eigen::Isometry3d end = servoOnOneBallFrom(
      start_q, behind, offset, 8.0, params,
      [&](const Eigen::Isometry3d& tool, const Eigen::Vector3d& b) {
        worst = std::max(worst, std::abs(std::remainder(heading(tool) - start, 2.0 * M_PI)));
        ball = b;
      });
  *aim_error = (end.translation() - end.linear() * behind - ball).head<2>().norm();
  return worst;
}

}  // namespace

TEST(BallServo, HoldsTheHeadingTheToolHadWhenItStarted) {
  // The palm side (tool x) must keep facing where the IBVS left it (the drawer's front plate):
  // the slide and the lift act along it. Pointing down only, with the yaw free, the servo
  // turned the hand 90-180 degrees within 40 s (ball seeds 1 and 3, bags).
  const Eigen::Vector3d beside(0.05, -0.15, -0.35), across(-0.10, 0.20, -0.35);
  const oc::CoreParams shipped;  // adaptive damping, no re-solve
  for (const Eigen::Vector3d& offset : {beside, across}) {
    double aim_error = INFINITY;
    EXPECT_LT(worstTurn(ballStart(), offset, shipped, &aim_error), 0.05) << offset.transpose();
    EXPECT_LT(aim_error, 5e-3) << offset.transpose();
  }
  // From the wound-up pose of seed 3 at 35 s with the constant lambda (J1 at its limit, J3 near
  // it), which the adaptive damping keeps the arm out of: with J1 clamped the hold only limits
  // the turn (0.12 rad against 0.81 free); re-solving with J1 fixed keeps it.
  Eigen::VectorXd seed3(7);
  seed3 << -2.55, -0.55, 2.75, 2.0, -0.05, 0.38, 0.12;
  double aim_error = INFINITY;
  oc::CoreParams free_yaw = shipped;
  free_yaw.ball.hold_heading = false;
  EXPECT_LT(worstTurn(seed3, beside, shipped, &aim_error),
            0.5 * worstTurn(seed3, beside, free_yaw, &aim_error));
  oc::CoreParams resolving = shipped;
  resolving.safety.resolve_clamped_joints = true;
  for (const Eigen::Vector3d& offset : {beside, across})
    EXPECT_LT(worstTurn(seed3, offset, resolving, &aim_error), 0.05) << offset.transpose();
}

namespace {

// The ball task's slide (push_toward_front_plate, an IMPEDANCE command): the hand moves along
// tool x at 3 cm/s from the ball-task start pose, the ball ahead of it (tool frame
// (0.13, 0, 0.08) at the start: in front of the fingertips, on the floor) moves with it and
// drifts along -tool y at `drift` m/s. Detections (3-D) every tick until `seen_until`. Returns
// the ball's final lateral offset from the tool (tool y) and the tool's lateral travel.
struct SlideRun {
  double ball_y = NAN;  // m, ball in the final tool frame
  double tool_y = NAN;  // m, tool travel along the start tool y
  double tool_x = NAN;  // m, tool travel along the start tool x
  bool held = false;
};

SlideRun slide(bool center_on_ball, double drift, double seconds,
               const Eigen::Vector3d& ball_start_tool = Eigen::Vector3d(0.13, 0.0, 0.08),
               double seen_until = INFINITY) {
  auto kin = loadKinematics();
  oc::ControllerCore core(*kin, oc::CoreParams(), {});
  Inputs in;
  in.q = ballStart();
  in.command = impedanceCommand(1, Eigen::Vector3d::UnitX(), 0.03);
  in.command.center_on_ball = center_on_ball;
  in.have_command = true;
  const Eigen::Isometry3d start = kin->toolPose(in.q);
  const oc::CameraIntrinsics camera = testCamera();
  const double dt = 0.002;
  SlideRun r;
  Eigen::Vector3d ball = start * ball_start_tool;
  for (int k = 0; k * dt < seconds; ++k) {
    const double t = k * dt;
    ball = start * (ball_start_tool + Eigen::Vector3d(0.03 * t, -drift * t, 0.0));
    oc::BallDetectionSet balls = detect({ball}, kin->cameraPose(in.q), t, true);
    if (t > seen_until) balls.balls.clear();
    oc::TickInputs ti = in.at(t);
    ti.balls = &balls;
    ti.camera = &camera;
    const oc::TickOutput out = core.tick(ti);
    r.held |= out.holding;
    in.q += out.qdot * dt;
  }
  const Eigen::Isometry3d end = kin->toolPose(in.q);
  r.ball_y = (end.inverse() * ball).y();
  const Eigen::Vector3d travel =
      start.linear().transpose() * (end.translation() - start.translation());
  r.tool_y = travel.y();
  r.tool_x = travel.x();
  return r;
}

}  // namespace

// Light grasping seed 6 at 8182232: the pushed ball drifted 7 cm sideways of the
// fingers during the slide and squirted out when they closed; the pick-up tolerates about 1 cm.
TEST(CenterOnBall, TheSlideFollowsABallDriftingSideways) {
  const SlideRun followed = slide(true, 0.01, 4.0);
  ASSERT_FALSE(followed.held);
  EXPECT_LT(std::abs(followed.ball_y), 5e-3);
  EXPECT_NEAR(followed.tool_y, -0.04, 5e-3);
  EXPECT_NEAR(followed.tool_x, 0.12, 0.01);         // the slide itself goes on
  const SlideRun sprung = slide(false, 0.01, 4.0);  // the spring holds the start's lateral place
  EXPECT_NEAR(sprung.ball_y, -0.04, 5e-3);
  EXPECT_LT(std::abs(sprung.tool_y), 2e-3);
}

TEST(CenterOnBall, BallsBesideOrBehindTheHandAreNotFollowed) {
  // 8 cm aside: beyond center_window (5 cm); 5 cm behind the tool origin; beyond center_reach
  for (const Eigen::Vector3d& ball :
       {Eigen::Vector3d(0.13, 0.08, 0.08), Eigen::Vector3d(-0.05, 0.02, 0.08),
        Eigen::Vector3d(0.35, 0.02, 0.08)}) {
    const SlideRun r = slide(true, 0.0, 2.0, ball);
    EXPECT_LT(std::abs(r.tool_y), 2e-3) << ball.transpose();
  }
}

TEST(CenterOnBall, LosingTheBallHoldsWhereTheLastDetectionLeftTheHand) {
  // seen for 2 s while drifting 1 cm/s, then not at all: the hand keeps the -2 cm it reached and
  // neither springs back to the start nor follows further
  const SlideRun r = slide(true, 0.01, 4.0, Eigen::Vector3d(0.13, 0.0, 0.08), 2.0);
  EXPECT_NEAR(r.tool_y, -0.02, 4e-3);
}
