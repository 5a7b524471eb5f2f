// BALL_SERVO: the end effector pointing down, descending, servoed in x-y over the closest ball
// (ControllerCommand.BALL_SERVO).
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include "online_behavior_selection/controllers/controller.h"
#include "online_behavior_selection/controllers/motion_common.h"

namespace obs_controllers {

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
class BallServoController : public Controller {
 public:
  BallServoController(const BallServoParams& ball, const ImpedanceParams& impedance)
      : params_(ball), impedance_(impedance) {}

  // Controller: needs the wrench (the guard); reads the ball detections and camera_info when
  // there are any (it searches without).
  ControllerNeeds needs() const override { return {true, false}; }
  std::string checkCommand(const CommandSpec& cmd) const override {
    return checkMotionCommand(cmd, false);
  }
  void starting(const CommandSpec& cmd, const ControlInput&) override { activate(cmd); }
  ControlResult update(const ControlInput& input) override {
    return compute(input.state, *input.in.wrench, input.in.balls, input.in.camera, input.in.now);
  }
  // An IBVS controller leaves the tool facing the drawer: the heading is taken anew after it.
  void peerStarting(int type) override {
    if (type == kIbvs) forgetHeading();
  }
  void reconfigure(const CoreParams& params) override { setParams(params.ball, params.impedance); }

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

}  // namespace obs_controllers
