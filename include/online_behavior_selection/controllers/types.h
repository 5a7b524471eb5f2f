// Plain data shared by the controller core: commands, parameters and sensor inputs (no ROS).
// The parameters' built-in defaults come from their declaration, cfg/controller_parameters.yaml
// (the generated controller_parameter_table.h), which also gives each one's meaning and range.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "online_behavior_selection/controllers/controller_parameter_table.h"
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
  Vector6d default_stiffness = Vector6d(parameters::defaults::impedance_default_stiffness.data());
  // N s/m: v = (K e + F) / D on held axes
  double linear_damping = parameters::defaults::impedance_linear_damping;
  // N m s/rad
  double angular_damping = parameters::defaults::impedance_angular_damping;
  // m/s per N of force error on servoed axes
  double force_gain = parameters::defaults::impedance_force_gain;
  // rad/s per N m of torque error on servoed axes
  double torque_gain = parameters::defaults::impedance_torque_gain;
  // N, compliance ignores smaller forces (sensor noise)
  double force_deadband = parameters::defaults::impedance_force_deadband;
  // N m
  double torque_deadband = parameters::defaults::impedance_torque_deadband;
  // center_on_ball: the ball followed is the detection ahead of the tool origin along tool x
  // (0 < x <= center_reach) nearest the held lateral place, and within center_window of it.
  // m
  double center_reach = parameters::defaults::impedance_center_reach;
  // m
  double center_window = parameters::defaults::impedance_center_window;
  // center_on_contact: while -Fx >= contact_center_min_force (and before the command's motion),
  // the lateral rest place moves at contact_center_gain * Tz (past contact_center_deadband),
  // capped at contact_center_max_speed, and leads the tool sideways by at most
  // contact_center_max_lead.
  // m/s per N m
  double contact_center_gain = parameters::defaults::impedance_contact_center_gain;
  // N
  double contact_center_min_force = parameters::defaults::impedance_contact_center_min_force;
  // N m
  double contact_center_deadband = parameters::defaults::impedance_contact_center_deadband;
  // m/s
  double contact_center_max_speed = parameters::defaults::impedance_contact_center_max_speed;
  // m
  double contact_center_max_lead = parameters::defaults::impedance_contact_center_max_lead;
};

struct BallServoParams {
  // 1/s, horizontal position servo over the ball
  double xy_gain = parameters::defaults::ball_servo_xy_gain;
  // 1/s, tool z toward world -z
  double orientation_gain = parameters::defaults::ball_servo_orientation_gain;
  // m/s
  double max_xy_speed = parameters::defaults::ball_servo_max_xy_speed;
  // N, |F| above it stops the descent
  double force_guard = parameters::defaults::ball_servo_force_guard;
  // s, older detections are not servoed on
  double detection_timeout = parameters::defaults::ball_servo_detection_timeout;
  // m, no descent while the horizontal error is larger
  double descend_within = parameters::defaults::ball_servo_descend_within;
  // m, tool origin above the ball centre while off target
  double approach_height = parameters::defaults::ball_servo_approach_height;
  // m, lower than approach_height - this: rise before moving
  double approach_band = parameters::defaults::ball_servo_approach_band;
  // m, tool origin above the last ball while none is remembered
  double search_height = parameters::defaults::ball_servo_search_height;
  // m, horizontal travel along the camera's look before any ball has been seen (0: none)
  double search_forward = parameters::defaults::ball_servo_search_forward;
  // m, with no ball in view, none targeted and none remembered to look at: sweep at
  // search_height along the front plate (perpendicular to the held heading), to the last ball's
  // place +-search_step, +-2 search_step, ... up to +-search_sweep, looking looked_for at each,
  // then over again (0: hold at search_height over the last ball)
  double search_sweep = parameters::defaults::ball_servo_search_sweep;
  // m
  double search_step = parameters::defaults::ball_servo_search_step;
  // s, a ball lost from view is servoed on (base frame) this long
  double target_memory = parameters::defaults::ball_servo_target_memory;
  // s, every ball seen while servoing is remembered (base frame) this long; with none in view and
  // no target, the servo goes to look from search_height over the nearest remembered (0: off)
  double seen_memory = parameters::defaults::ball_servo_seen_memory;
  // s over a remembered ball without a detection: forget it
  double looked_for = parameters::defaults::ball_servo_looked_for;
  // rad, balls are remembered only with the camera within this of looking straight down
  double seen_max_tilt = parameters::defaults::ball_servo_seen_max_tilt;
  // m, a detection this near the remembered ball is that ball
  double same_ball = parameters::defaults::ball_servo_same_ball;
  // s guarded over the target: its approach is blocked, next ball
  double blocked_after = parameters::defaults::ball_servo_blocked_after;
  // s a blocked ball is not servoed on
  double blocked_memory = parameters::defaults::ball_servo_blocked_memory;
  // m, depth from apparent radius when 3-D is missing
  double ball_radius = parameters::defaults::ball_servo_ball_radius;
  // With a target offset, take the ball foremost along the slide direction (-offset, horizontal)
  // rather than the one closest to where the offset tool aims; false: the paper's closest ball.
  bool foremost_along_offset = parameters::defaults::ball_servo_foremost_along_offset;
  // Hold the horizontal heading of tool x (the palm side, along which the slide and the lift
  // act) that the tool had when the servo first ran after an IBVS controller, with
  // orientation_gain; false: only tool z is servoed (down), the yaw is left free.
  bool hold_heading = parameters::defaults::ball_servo_hold_heading;
};

struct IbvsParams {
  // lambda (1/s) when the command's servo_gain is 0
  double default_gain = parameters::defaults::ibvs_default_gain;
  // Lowe ratio for SIFT matches
  double ratio_test = parameters::defaults::ibvs_ratio_test;
  // Which matches enter the feature memory: "pnp" (those one rigid camera motion from the goal
  // view explains: PnP RANSAC of the goal's 3-D points) or "fundamental" (those on the epipolar
  // lines of a fundamental matrix, 3 px: the drawer task's).
  std::string outlier_check = parameters::defaults::ibvs_outlier_check;
  // px (at the image's resolution), "pnp": a match whose goal-view 3-D point, moved by the camera
  // motion PnP RANSAC finds, lands farther than this from its pixel is an outlier.
  double inlier_reprojection_px = parameters::defaults::ibvs_inlier_reprojection_px;
  // SIFT runs on the image scaled by this (speed)
  double image_scale = parameters::defaults::ibvs_image_scale;
  // keypoints per image (0 = all)
  int sift_features = parameters::defaults::ibvs_sift_features;
  // point features in the servo law (tick cost grows with it)
  int max_features = parameters::defaults::ibvs_max_features;
  // fewer -> hold
  int min_features = parameters::defaults::ibvs_min_features;
  // s, older remembered 3-D feature positions are dropped
  double memory_max_age = parameters::defaults::ibvs_memory_max_age;
  // m, points nearer (or behind) the camera are not used
  double min_depth = parameters::defaults::ibvs_min_depth;
  // s, an external servo-law result older than this holds
  double law_timeout = parameters::defaults::ibvs_law_timeout;
  // s, first-order low-pass on the IBVS tool twist (0 = off). Each camera frame changes the
  // matched feature subset and so steps the law; unfiltered, the steps shook the arm.
  double twist_time_constant = parameters::defaults::ibvs_twist_time_constant;
  // Damping mu of the servo law's inverse, v = -lambda (L^T L + mu^2 I)^-1 L^T e (0 = ViSP's
  // pseudo-inverse). A planar scene seen from afar makes lateral translation and pan nearly
  // indistinguishable (a small singular value of L); undamped, image noise in that direction
  // drove the arm back and forth at 5-15 Hz.
  double law_damping = parameters::defaults::ibvs_law_damping;
  // rad/s^2, ramp on the joint commands while an IBVS controller runs (0 = only the global
  // max_joint_acceleration). Near the wrist singularity of the drawer's reach a smooth twist
  // still reverses J5 and J7 within a frame, and the driver's servo overshot those reversals
  // past the tool-speed envelope. Only the IBVS is ramped, so the contact controllers the
  // supervisor switches to after a push still take over at full speed (a global ramp lost
  // pushed episodes: doc/controllers.md).
  double max_joint_acceleration = parameters::defaults::ibvs_max_joint_acceleration;
};

struct CoreParams {
  SafetyParams safety;
  ImpedanceParams impedance;
  BallServoParams ball;
  IbvsParams ibvs;
  ReferenceTrackingParams tracking;
  // s
  double joint_state_timeout = parameters::defaults::joint_state_timeout;
  // s
  double wrench_timeout = parameters::defaults::wrench_timeout;
  // s
  double image_timeout = parameters::defaults::image_timeout;
  // s, 0 = a command never expires
  double command_timeout = parameters::defaults::command_timeout;
};

// A number as error messages show it (shortest form, as std::ostream writes it).
std::string formatNumber(double v);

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
