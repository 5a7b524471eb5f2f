// Plain data shared by the controller core: commands, parameters and sensor inputs (no ROS).
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "online_behavior_selection/controllers/kinematics.h"
#include "online_behavior_selection/controllers/reference_tracking.h"
#include "online_behavior_selection/controllers/safety.h"

namespace obs_controllers {

// Values of ControllerCommand.type (the controllers each runs: controller_registry.h).
enum ControllerType : uint8_t { kHold = 0, kIbvs = 1, kBallServo = 2, kImpedance = 3 };

// Mirror of online_behavior_selection/ControllerCommand; vectors in the tool frame.
struct CommandSpec {
  uint32_t sequence = 0;
  std::string state, controller;
  int type = kHold;
  std::string target_view;
  double servo_gain = 0.0;
  Eigen::Vector3d motion_direction = Eigen::Vector3d::Zero();
  double speed = 0.0;
  double motion_delay = 0.0;  // IMPEDANCE: s after activation before the motion starts
  Eigen::Vector3d target_offset = Eigen::Vector3d::Zero();  // BALL_SERVO, tool frame
  bool center_on_ball = false;     // IMPEDANCE: tool y follows the detected ball ahead
  bool center_on_contact = false;  // IMPEDANCE: tool y centres a contact pressing back on tool x
  Vector6d desired_wrench = Vector6d::Zero();
  std::array<bool, 6> wrench_servo_axes{};
  Vector6d stiffness = Vector6d::Zero();
  double hand_inflation = 0.0;
  std::string reason;
};

// Same selection = same controller keeps running (the supervisor re-sends at a low rate).
bool sameSelection(const CommandSpec& a, const CommandSpec& b);

struct ImpedanceParams {
  Vector6d default_stiffness = (Vector6d() << 300, 300, 300, 10, 10, 10).finished();
  double linear_damping = 100.0;  // N s/m: v = (K e + F) / D on held axes
  double angular_damping = 5.0;   // N m s/rad
  double force_gain = 0.004;      // m/s per N of force error on servoed axes
  double torque_gain = 0.05;      // rad/s per N m of torque error on servoed axes
  double force_deadband = 1.0;    // N, compliance ignores smaller forces (sensor noise)
  double torque_deadband = 0.1;   // N m
  // center_on_ball: the ball followed is the detection ahead of the tool origin along tool x
  // (0 < x <= center_reach) nearest the held lateral place, and within center_window of it.
  double center_reach = 0.30;   // m
  double center_window = 0.05;  // m
  // center_on_contact: while -Fx >= contact_center_min_force (and before the command's motion),
  // the lateral rest place moves at contact_center_gain * Tz (past contact_center_deadband),
  // capped at contact_center_max_speed, and leads the tool sideways by at most
  // contact_center_max_lead.
  double contact_center_gain = 0.5;        // m/s per N m
  double contact_center_min_force = 6.0;   // N
  double contact_center_deadband = 0.01;   // N m
  double contact_center_max_speed = 0.05;  // m/s
  double contact_center_max_lead = 0.02;   // m
};

struct BallServoParams {
  double xy_gain = 1.0;            // 1/s, horizontal position servo over the ball
  double orientation_gain = 1.0;   // 1/s, tool z toward world -z
  double max_xy_speed = 0.08;      // m/s
  double force_guard = 8.0;        // N, |F| above it stops the descent
  double detection_timeout = 0.5;  // s, older detections are not servoed on
  double descend_within = 0.03;    // m, no descent while the horizontal error is larger
  double approach_height = 0.2;    // m, tool origin above the ball centre while off target
  double approach_band = 0.05;     // m, lower than approach_height - this: rise before moving
  double search_height = 0.32;     // m, tool origin above the last ball while none is remembered
  double search_forward = 0.25;    // m, horizontal travel along the camera's look before any
                                   // ball has been seen (0: none)
  // m, with no ball in view, none targeted and none remembered to look at: sweep at
  // search_height along the front plate (perpendicular to the held heading), to the last ball's
  // place +-search_step, +-2 search_step, ... up to +-search_sweep, looking looked_for at each,
  // then over again (0: hold at search_height over the last ball)
  double search_sweep = 0.24;
  double search_step = 0.12;   // m
  double target_memory = 5.0;  // s, a ball lost from view is servoed on (base frame) this long
  // s, every ball seen while servoing is remembered (base frame) this long; with none in view and
  // no target, the servo goes to look from search_height over the nearest remembered (0: off)
  double seen_memory = 60.0;
  double looked_for = 1.0;       // s over a remembered ball without a detection: forget it
  double seen_max_tilt = 0.5;    // rad, balls are remembered only with the camera within this of
                                 // looking straight down
  double same_ball = 0.04;       // m, a detection this near the remembered ball is that ball
  double blocked_after = 2.0;    // s guarded over the target: its approach is blocked, next ball
  double blocked_memory = 30.0;  // s a blocked ball is not servoed on
  double ball_radius = 0.0335;   // m, depth from apparent radius when 3-D is missing
  // With a target offset, take the ball foremost along the slide direction (-offset, horizontal)
  // rather than the one closest to where the offset tool aims; false: the paper's closest ball.
  bool foremost_along_offset = true;
  // Hold the horizontal heading of tool x (the palm side, along which the slide and the lift
  // act) that the tool had when the servo first ran after an IBVS controller, with
  // orientation_gain; false: only tool z is servoed (down), the yaw is left free.
  bool hold_heading = true;
};

struct IbvsParams {
  double default_gain = 0.5;  // lambda (1/s) when the command's servo_gain is 0
  double ratio_test = 0.6;    // Lowe ratio for SIFT matches
  // Which matches enter the feature memory: "pnp" (those one rigid camera motion from the goal
  // view explains: PnP RANSAC of the goal's 3-D points) or "fundamental" (those on the epipolar
  // lines of a fundamental matrix, 3 px: the drawer task's).
  std::string outlier_check = "pnp";
  // px (at the image's resolution), "pnp": a match whose goal-view 3-D point, moved by the camera
  // motion PnP RANSAC finds, lands farther than this from its pixel is an outlier.
  double inlier_reprojection_px = 8.0;
  double image_scale = 0.5;      // SIFT runs on the image scaled by this (speed)
  int sift_features = 1000;      // keypoints per image (0 = all)
  int max_features = 16;         // point features in the servo law (tick cost grows with it)
  int min_features = 4;          // fewer -> hold
  double memory_max_age = 60.0;  // s, older remembered 3-D feature positions are dropped
  double min_depth = 0.05;       // m, points nearer (or behind) the camera are not used
  double law_timeout = 0.02;     // s, an external servo-law result older than this holds
  // s, first-order low-pass on the IBVS tool twist (0 = off). Each camera frame changes the
  // matched feature subset and so steps the law; unfiltered, the steps shook the arm.
  double twist_time_constant = 0.15;
  // Damping mu of the servo law's inverse, v = -lambda (L^T L + mu^2 I)^-1 L^T e (0 = ViSP's
  // pseudo-inverse). A planar scene seen from afar makes lateral translation and pan nearly
  // indistinguishable (a small singular value of L); undamped, image noise in that direction
  // drove the arm back and forth at 5-15 Hz.
  double law_damping = 0.1;
  // rad/s^2, ramp on the joint commands while an IBVS controller runs (0 = only the global
  // max_joint_acceleration). Near the wrist singularity of the drawer's reach a smooth twist
  // still reverses J5 and J7 within a frame, and the driver's servo overshot those reversals
  // past the tool-speed envelope. Only the IBVS is ramped, so the contact controllers the
  // supervisor switches to after a push still take over at full speed (a global ramp lost
  // pushed episodes: doc/controllers.md).
  double max_joint_acceleration = 0.0;
};

struct CoreParams {
  SafetyParams safety;
  ImpedanceParams impedance;
  BallServoParams ball;
  IbvsParams ibvs;
  ReferenceTrackingParams tracking;
  double joint_state_timeout = 0.05;  // s
  double wrench_timeout = 0.1;        // s
  double image_timeout = 0.5;         // s
  double command_timeout = 2.0;       // s, 0 = a command never expires
};

// Empty if valid; else "<key> = <value>: <why>" for the first bad entry. The tracker's lists are
// checked against the length of reference_tracking/position_gain; validateTracking checks them
// against the chain once it is known.
std::string validateParams(const CoreParams& p);

struct CameraIntrinsics {
  double fx = 0, fy = 0, cx = 0, cy = 0;
  int width = 0, height = 0;
  bool valid() const { return fx > 0 && fy > 0 && width > 0 && height > 0; }
};

struct BallObservation {
  double u = 0, v = 0, radius_px = 0;
  Eigen::Vector3d p_camera = Eigen::Vector3d::Constant(NAN);  // NaN when depth was missing
};

struct BallDetectionSet {
  double time = 0;  // receipt time, core clock
  std::vector<BallObservation> balls;
};

// Kinematic state of one tick.
struct RobotState {
  Eigen::VectorXd q;
  Eigen::Isometry3d tool = Eigen::Isometry3d::Identity();    // tool in base
  Eigen::Isometry3d camera = Eigen::Isometry3d::Identity();  // camera optical frame in base
};

// Joint state: reorders by name into chain order; empty string if accepted, else why not.
std::string jointStateToChainOrder(const std::vector<std::string>& names,
                                   const std::vector<double>& positions,
                                   const std::vector<std::string>& chain_names, Eigen::VectorXd* q);

}  // namespace obs_controllers
