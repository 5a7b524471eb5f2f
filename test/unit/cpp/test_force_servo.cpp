// Impedance with force servoing against a spring contact model: the arm (kinematic, integrating
// the commanded joint velocities) pushes a plate until the measured force is the desired one.
#include <gtest/gtest.h>

#include <cmath>

#include "test_helpers.h"

using namespace obs_test;

namespace {

// A plate perpendicular to the initial tool z, `gap` ahead of the tool. Returns the wrench of the
// environment on the tool in the tool frame (contact at the tool origin).
struct SpringPlate {
  Eigen::Vector3d point, normal;  // base frame; normal points back toward the robot
  double stiffness = 2000.0;      // N/m
  oc::Vector6d wrench(const Eigen::Isometry3d& tool) const {
    const double depth = (point - tool.translation()).dot(normal);  // > 0: penetrating
    oc::Vector6d w = oc::Vector6d::Zero();
    if (depth > 0.0) w.head<3>() = tool.linear().transpose() * (normal * stiffness * depth);
    return w;
  }
};

struct ServoRun {
  Eigen::Isometry3d start, end;
  oc::Vector6d final_wrench;
  bool held = false;
};

ServoRun simulate(oc::CommandSpec cmd, double seconds, double gap) {
  auto kin = loadKinematics();
  oc::CoreParams params;
  oc::ControllerCore core(*kin, params, {});
  Inputs in;
  in.q = workingConfiguration();
  in.command = cmd;
  in.have_command = true;
  ServoRun run;
  run.start = kin->toolPose(in.q);
  SpringPlate plate;
  plate.normal = -run.start.linear().col(2);
  plate.point = run.start.translation() - plate.normal * gap;
  const double dt = 0.002;
  for (int k = 0; k * dt < seconds; ++k) {
    in.wrench = plate.wrench(kin->toolPose(in.q));
    const oc::TickOutput out = core.tick(in.at(k * dt));
    run.held |= out.holding;
    in.q += out.qdot * dt;
  }
  run.end = kin->toolPose(in.q);
  run.final_wrench = plate.wrench(run.end);
  return run;
}

oc::CommandSpec pushCommand(double desired_fz) {
  oc::CommandSpec c = impedanceCommand(1, Eigen::Vector3d::Zero(), 0.0);
  c.wrench_servo_axes[2] = true;
  c.desired_wrench[2] = desired_fz;
  return c;
}

}  // namespace

TEST(ForceServo, ApproachesThePlateAndSettlesAtMinusFiveNewtons) {
  const ServoRun run = simulate(pushCommand(-5.0), 6.0, 0.01);
  EXPECT_FALSE(run.held);
  EXPECT_NEAR(run.final_wrench[2], -5.0, 0.05);
  EXPECT_NEAR(run.final_wrench[0], 0.0, 1e-6);
  // the other axes were held by the stiffness: no lateral drift, no rotation
  const Eigen::Vector3d moved =
      run.start.linear().transpose() * (run.end.translation() - run.start.translation());
  EXPECT_LT(moved.head<2>().norm(), 1e-3);
  EXPECT_NEAR(moved.z(), 0.01 + 5.0 / 2000.0, 1e-3);  // gap + spring compression
  EXPECT_LT(Eigen::AngleAxisd(run.start.linear().transpose() * run.end.linear()).angle(), 0.01);
}

TEST(ForceServo, PullsBackWhenPressingTooHard) {
  // Start 1 cm inside the plate (20 N): the servo must back off to 5 N.
  const ServoRun run = simulate(pushCommand(-5.0), 6.0, -0.01);
  EXPECT_NEAR(run.final_wrench[2], -5.0, 0.05);
}

TEST(ForceServo, SlidesAlongXWhileKeepingTheContactForce) {
  oc::CommandSpec c = pushCommand(-5.0);
  c.motion_direction = Eigen::Vector3d::UnitX();
  c.speed = 0.02;
  const ServoRun run = simulate(c, 5.0, 0.005);
  EXPECT_NEAR(run.final_wrench[2], -5.0, 0.1);
  const Eigen::Vector3d moved =
      run.start.linear().transpose() * (run.end.translation() - run.start.translation());
  EXPECT_NEAR(moved.x(), 0.02 * 5.0, 0.01);
  EXPECT_LT(std::abs(moved.y()), 2e-3);
}

TEST(Impedance, HeldAxesComplyWithAnExternalPush) {
  auto kin = loadKinematics();
  oc::ImpedanceParams params;
  oc::ImpedanceController impedance(params);
  oc::RobotState state;
  state.q = workingConfiguration();
  state.tool = kin->toolPose(state.q);
  impedance.activate(impedanceCommand(1, Eigen::Vector3d::Zero(), 0.0), state, 0.0);
  oc::Vector6d push = oc::Vector6d::Zero();
  push[1] = 11.0;  // 11 N along tool y, 1 N of it in the deadband
  const oc::Vector6d v = impedance.toolFrameTwist(state, push, 0.0);
  EXPECT_NEAR(v[1], 10.0 / params.linear_damping, 1e-12);
  EXPECT_NEAR(v.head<1>().norm() + v.tail<4>().norm(), 0.0, 1e-12);
}

// grasp_and_pull: the hand presses the handle while its fingers close, and only then pulls.
TEST(Impedance, MotionStartsOnlyAfterTheDelayOfEachActivation) {
  auto kin = loadKinematics();
  oc::ImpedanceController impedance{oc::ImpedanceParams()};
  oc::RobotState state;
  state.q = workingConfiguration();
  state.tool = kin->toolPose(state.q);
  oc::CommandSpec pull = impedanceCommand(1, Eigen::Vector3d(0, 0, -1), 0.03);
  pull.motion_delay = 2.0;
  impedance.activate(pull, state, 10.0);
  const oc::Vector6d none = oc::Vector6d::Zero();
  EXPECT_NEAR(impedance.toolFrameTwist(state, none, 10.0)[2], 0.0, 1e-12);
  EXPECT_NEAR(impedance.toolFrameTwist(state, none, 11.9)[2], 0.0, 1e-12);
  EXPECT_NEAR(impedance.toolFrameTwist(state, none, 12.0)[2], -0.03, 1e-12);
  EXPECT_NEAR(impedance.toolFrameTwist(state, none, 30.0)[2], -0.03, 1e-12);
  impedance.activate(pull, state, 40.0);  // a switch away and back waits again
  EXPECT_NEAR(impedance.speedAt(41.5), 0.0, 1e-12);
  pull.motion_delay = 0.0;
  impedance.activate(pull, state, 50.0);
  EXPECT_NEAR(impedance.speedAt(50.0), 0.03, 1e-12);
  pull.motion_delay = -1.0;
  EXPECT_NE(impedance.checkCommand(pull).find("motion_delay"), std::string::npos);
}

namespace {

// A ball pressed against the front plate ahead of the hand (base frame, fixed): the hand feels the
// plate's push through it, -press_n along tool x, and the torque of that push about tool z, which
// grows with the ball's lateral offset from the hand's axis (Tz = press_n * ball tool y).
// With a wall (travel along the start's tool y at which a stiff wall stops the hand; NAN: none)
// the wall pushes back on the hand along tool y.
// Returns the ball's final lateral offset (tool y), the tool's travel along its start y and the
// wall's last push (tool y, N).
struct PressRun {
  double ball_y = NAN;
  double tool_y = NAN;
  double wall_force = 0.0;
};

PressRun pressBall(bool center_on_contact, double press_n, double ball_y, double seconds,
                   double speed = 0.0, double motion_delay = 0.0, double wall_y = NAN) {
  auto kin = loadKinematics();
  oc::ControllerCore core(*kin, oc::CoreParams(), {});
  Inputs in;
  in.q = workingConfiguration();
  // a lift (tool -z) after the delay, or no motion; the push on the plate force-servoed
  in.command = impedanceCommand(1, -Eigen::Vector3d::UnitZ(), speed);
  in.command.motion_delay = motion_delay;
  in.command.center_on_contact = center_on_contact;
  in.command.wrench_servo_axes[0] = true;
  in.command.desired_wrench[0] = -press_n;
  in.have_command = true;
  const Eigen::Isometry3d start = kin->toolPose(in.q);
  const Eigen::Vector3d ball = start * Eigen::Vector3d(0.1, ball_y, 0.0);
  const double dt = 0.002;
  PressRun r;
  auto travel = [&] {
    const Eigen::Isometry3d now = kin->toolPose(in.q);
    return (start.linear().transpose() * (now.translation() - start.translation())).y();
  };
  for (int k = 0; k * dt < seconds; ++k) {
    const Eigen::Isometry3d tool = kin->toolPose(in.q);
    in.wrench = oc::Vector6d::Zero();
    in.wrench[0] = -press_n;
    in.wrench[5] = press_n * (tool.inverse() * ball).y();
    const double into_wall =
        std::isnan(wall_y) ? 0.0 : std::copysign(1.0, wall_y) * (travel() - wall_y);
    r.wall_force = into_wall > 0.0 ? -std::copysign(2e4 * into_wall, wall_y) : 0.0;  // 20 kN/m
    in.wrench[1] = r.wall_force;
    const oc::TickOutput out = core.tick(in.at(k * dt));
    in.q += out.qdot * dt;
  }
  r.ball_y = (kin->toolPose(in.q).inverse() * ball).y();
  r.tool_y = travel();
  return r;
}

}  // namespace

// The ball task's grasp at the plate tolerates about 1 cm of lateral offset, and a ball 2 cm off
// squirts out as the fingers close (tools/ball_pickup_reach.py --lateral).
TEST(CenterOnContact, TheHandCentresABallPressedOffItsAxis) {
  for (double off : {0.02, -0.02}) {
    const PressRun centred = pressBall(true, 8.0, off, 2.0);
    EXPECT_LT(std::abs(centred.ball_y), 3e-3) << off;
    EXPECT_NEAR(centred.tool_y, off, 3e-3) << off;
    const PressRun sprung = pressBall(false, 8.0, off, 2.0);  // the spring holds the start's y
    EXPECT_LT(std::abs(sprung.tool_y), 2e-3) << off;
  }
}

TEST(CenterOnContact, NotWithoutAPushFromAhead) {
  // 3 N: the fingertips' friction on the drawer floor during the slide, below min_force (6 N)
  EXPECT_LT(std::abs(pressBall(true, 3.0, 0.02, 2.0).tool_y), 2e-3);
}

TEST(CenterOnContact, StopsOnceTheMotionStarts) {
  // lifting after a 0.3 s delay: the hand centres only during the delay, then carries the contact
  // (at most contact_center_max_speed 0.05 m/s for 0.3 s: 15 mm of the 30 mm off)
  const PressRun r = pressBall(true, 8.0, 0.03, 2.0, 0.03, 0.3);
  EXPECT_GT(r.tool_y, 5e-3);  // it did move during the delay
  EXPECT_LT(r.tool_y, 0.015 + 1e-3);
  EXPECT_GT(r.ball_y, 0.014);
}

TEST(CenterOnContact, PressesABoundedForceOnAWallBesideTheHand) {
  // The ball 3 cm off keeps the torque on, the wall stops the hand after 5 mm: the rest place
  // leads the hand by at most contact_center_max_lead, so the wall takes at most about
  // stiffness x lead (300 N/m x 0.02 m = 6 N) plus the compliance's deadband (1 N), however long
  // the push lasts (unbounded, 0.05 m/s for 5 s would wind the spring up by 25 cm: 75 N).
  for (double side : {1.0, -1.0}) {
    const PressRun r = pressBall(true, 8.0, side * 0.03, 5.0, 0.0, 0.0, side * 0.005);
    EXPECT_NEAR(r.tool_y, side * 0.005, 1e-3) << side;
    EXPECT_GT(std::abs(r.wall_force), 4.0) << side;  // it does press: the centring acted
    EXPECT_LT(std::abs(r.wall_force), 0.02 * 300.0 + 1.0 + 0.5) << side;
    EXPECT_LT(r.wall_force * side, 0.0) << side;  // the wall pushes the hand back
  }
}

TEST(CenterOnContact, TheLiftCarriesNoSidewaysSpringIntoAWall) {
  // As above with a lift (0.03 m/s along tool -z) after a 1.5 s squeeze: once it rises, the rest
  // place gives back the centring's lead, and the wall keeps at most what the compliance's 1 N
  // deadband leaves (kept, the lead would press 6-7 N, whose friction held the lift of ball
  // seed 5)
  for (double side : {1.0, -1.0}) {
    const PressRun r = pressBall(true, 8.0, side * 0.03, 3.0, 0.03, 1.5, side * 0.005);
    EXPECT_LT(std::abs(r.wall_force), 1.0 + 0.25) << side;
    EXPECT_LT(std::abs(r.tool_y), 0.005 + 1e-3) << side;
  }
}
