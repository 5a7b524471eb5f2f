// Controllers that map the robot state (and wrench, ball detections) to a desired tool twist:
// admittance-style impedance with force servoing, and the ball servo. Twists are [v; w] with
// base-frame axes, v at the tool origin.
#pragma once

#include <vector>

#include "online_behavior_selection/controllers/types.h"

namespace obs_controllers {

struct ControlResult {
  Vector6d twist = Vector6d::Zero();
  double error_norm = 0.0;
  std::string hold_reason;  // non-empty: this tick must hold
};

// Wrench convention: environment's force/torque on the tool, tool frame, at the tool origin.
// Motion along the command's direction at speed; flagged axes servo v = g (F - F_desired);
// other axes are springs to the pose at activation: v = (K e + F) / D (F past a deadband).
// With a motion_delay there is no motion for that long after activation (servo and springs act).
// With center_on_ball, each set of ball centres given (base frame, fresh detections) moves the
// spring's lateral (tool y) rest place onto the ball ahead of the hand (ImpedanceParams), so the
// hand follows a pushed ball that drifts sideways; with none given it holds the last place.
// With center_on_contact, while the environment presses back along tool x (-Fx at least
// contact_center_min_force) and the motion has not started (speed 0, or within motion_delay),
// the lateral rest place moves at contact_center_gain * Tz: a ball pressed against the front plate
// off the hand's axis twists the hand about tool z (Tz > 0 for a contact at tool +y), and the hand
// slides toward it until the torque vanishes, the ball between the middle fingers. Once the
// motion starts the hand carries the contact, and its torque no longer tells an offset. The rest
// place never leads the tool sideways by more than contact_center_max_lead, so a hand blocked
// beside it (a side wall) presses there with a bounded force, and when the motion starts it gives
// back what lead the centring left, so the lift carries no sideways spring.
// Times (activate's and compute's now) are seconds on the caller's clock.
class ImpedanceController {
 public:
  explicit ImpedanceController(const ImpedanceParams& params) : params_(params) {}
  void activate(const CommandSpec& cmd, const RobotState& state, double now);
  // New parameters from the next compute on, the running activation kept (its anchor, its
  // centring); the axes whose stiffness the command left to the default take the new one.
  void setParams(const ImpedanceParams& params);
  // balls_base: centres of the latest fresh detections (nullptr: none); used by center_on_ball.
  ControlResult compute(const RobotState& state, const Vector6d& wrench, double now,
                        const std::vector<Eigen::Vector3d>* balls_base = nullptr);
  // Tool-frame twist before conversion to base axes (exposed for tests).
  Vector6d toolFrameTwist(const RobotState& state, const Vector6d& wrench, double now) const;
  // Speed along motion_direction at time now (0 during the motion delay).
  double speedAt(double now) const;

 private:
  // How far the rest place is ahead of the tool along tool y (m).
  double lateralLead(const RobotState& state) const;
  ImpedanceParams params_;
  CommandSpec cmd_;
  double activated_at_ = 0.0;
  double last_compute_ = 0.0;       // the previous compute's now: integrates center_on_contact
  double centred_ = 0.0;            // m, center_on_contact's lateral moves of the rest place so far
  bool centring_released_ = false;  // the motion has started and the centring's lead is given back
  Vector6d stiffness_ = Vector6d::Zero();
  Eigen::Isometry3d anchor_ = Eigen::Isometry3d::Identity();
};

// Tool z servoed to world -z, descent at speed along world -z (stopped by the force guard),
// horizontal servo of the tool origin to the closest ball plus the command's target_offset (tool
// frame, horizontal part; 3-D ball from the detector, or from the apparent radius when its depth
// is missing). It descends only within descend_within of the target; off target, it servoes the
// tool origin to approach_height above the ball (reachable pointing down), and when lower than
// approach_height - approach_band and more than 2 descend_within off, it rises before moving
// sideways. Turning the tool down far from the ball swings the camera off the balls, so the last
// ball seen (base frame) is servoed on for target_memory; while remembered, detections farther than
// same_ball from it (another ball, once the servoed one is under the hand) are not switched to.
// While guarded the tool backs off along the contact force (at force_gain per newton above the
// guard, capped at speed). Guarded over the target for blocked_after in all, the ball's approach is
// blocked (the hand presses on the cabinet, say, and no contact state explains the force): that
// ball is skipped for blocked_memory and the closest other one is servoed on. With no ball
// remembered (lost or given up) it rises to search_height above the last one, without descent,
// goes to look over balls seen earlier, and with none of those left sweeps along the front plate
// (search_sweep).
// Flagged wrench axes are force-servoed as above.
class BallServoController {
 public:
  BallServoController(const BallServoParams& ball, const ImpedanceParams& impedance)
      : params_(ball), impedance_(impedance) {}
  // New parameters from the next compute on; what the servo remembers (balls, heading, search)
  // is kept.
  void setParams(const BallServoParams& ball, const ImpedanceParams& impedance) {
    params_ = ball;
    impedance_ = impedance;
  }
  // The remembered ball survives re-activation (a brief switch away and back), time-bounded.
  void activate(const CommandSpec& cmd) { cmd_ = cmd; }
  // The next compute takes the tool's heading anew (hold_heading). Called when an IBVS
  // controller starts: the heading it leaves faces the drawer.
  void forgetHeading() { heading_set_ = false; }
  ControlResult compute(const RobotState& state, const Vector6d& wrench,
                        const BallDetectionSet* balls, const CameraIntrinsics* camera, double now);
  // Ball (base frame) closest to tool origin - R target_offset (with foremost_along_offset and an
  // offset: the one foremost along -R target_offset, horizontal), not blocked at `now`; false if
  // none is usable.
  bool closestBall(const RobotState& state, const BallDetectionSet& balls,
                   const CameraIntrinsics* camera, double now, Eigen::Vector3d* p_base) const;

 private:
  // A ball was seen within target_memory before now.
  bool remembers(double now) const {
    return have_ball_ && now - last_seen_ <= params_.target_memory;
  }
  // p (base frame) is within same_ball of a ball found blocked within blocked_memory.
  bool isBlocked(const Eigen::Vector3d& p, double now) const;
  // closestBall's choice among base-frame ball centres.
  bool closestOf(const RobotState& state, const std::vector<Eigen::Vector3d>& balls_base,
                 double now, Eigen::Vector3d* p_base) const;
  // xy_gain * error, capped at max_xy_speed (horizontal servo, base frame).
  Eigen::Vector2d cappedXy(const Eigen::Vector2d& error) const;
  // Adds or refreshes the seen balls and drops those older than seen_memory.
  void rememberSeen(const std::vector<Eigen::Vector3d>& seen, double now);

  BallServoParams params_;
  ImpedanceParams impedance_;
  CommandSpec cmd_;
  bool have_ball_ = false;
  bool seen_a_ball_ = false;  // last_ball_ holds a ball seen (for its height)
  // Before any ball is seen: where the forward search started and its direction (base frame,
  // horizontal; zero if the camera already looked down). Kept across re-activations, like the
  // remembered ball, so a brief switch away does not restart it from a downward look.
  bool search_started_ = false;
  Eigen::Vector3d search_start_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d search_direction_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d last_ball_ = Eigen::Vector3d::Zero();  // base frame
  // hold_heading: unit horizontal direction (base frame) tool x is held along, once set
  bool heading_set_ = false;
  Eigen::Vector3d heading_ = Eigen::Vector3d::UnitX();
  double last_seen_ = 0.0;
  double guarded_on_target_ = 0.0;  // s, guarded over the current ball (time of ticks)
  double last_tick_ = NAN;
  struct BlockedBall {
    Eigen::Vector3d p_base;
    double since;
  };
  std::vector<BlockedBall> blocked_;
  // Every ball seen while this servo ran, so that, the target gone (lifted out, say), it looks
  // where the others were instead of waiting at the search height for one to come into view
  // (ball seed 2: two balls 0.09 and 0.28 m aside, neither in view for 66 s).
  struct SeenBall {
    Eigen::Vector3d p_base;
    double last_seen;
    double looked;  // s over it, no ball in view
  };
  std::vector<SeenBall> seen_;
  // The sweep (search_sweep): its centre (the last ball's place when it began, base frame), the
  // waypoint being gone to, and the time looked from it. Restarted when a ball is targeted.
  bool sweeping_ = false;
  Eigen::Vector3d sweep_centre_ = Eigen::Vector3d::Zero();
  int sweep_waypoint_ = 0;
  double sweep_looked_ = 0.0;
  // Lateral offset (m, along the plate) of sweep waypoint i: +step, -step, +2 step, -2 step, ...
  double sweepOffset(int i) const;
  // Number of waypoints of one sweep (0: no sweep).
  int sweepWaypoints() const;
};

// Rotation vector (axis * angle) of R.
Eigen::Vector3d rotationVector(const Eigen::Matrix3d& R);

// Base-frame centres of the usable detections: 3-D from the detector, else from the apparent
// radius of a ball of ball_radius (needs the camera intrinsics); others are skipped.
std::vector<Eigen::Vector3d> ballCentresInBase(const RobotState& state,
                                               const BallDetectionSet& balls,
                                               const CameraIntrinsics* camera, double ball_radius);

}  // namespace obs_controllers
