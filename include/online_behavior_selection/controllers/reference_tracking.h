// The joint reference the controller core keeps for itself, so that a driver that only tracks
// joint velocities (libbarrett's joint-velocity loop behind wam_node's jnt_vel_cmd, a ros_control
// velocity interface) holds a pose and builds a pressing force the way a position servo does.
//
// On such a loop a blocked or loaded joint only gets kp x its velocity error: nothing behind the
// stream holds a position, so a constant load (a gravity-compensation error, a held drawer)
// makes the arm drift, and a force servo v = g (F - F_desired) stalls short of the force (the
// loop's damping times the small commanded speed). The tracker integrates the joint velocities
// the controller commands into a reference q_ref and adds a PI correction on q_ref - q:
//   qdot = feedforward nominal + position_gain (q_ref - q) + integral,
//   integral' = integral_gain (q_ref - q),   q_ref' = nominal
// So a load is taken by the correction (the integral holds it without an error), and a force
// servo's motion into a surface winds q_ref into it: the pressing force is the correction's,
// built here, and it stops growing when the force servo is satisfied (nominal 0). On a position
// servo that tracks its own integral of the stream, q follows q_ref and the correction stays 0.
//
// After a push the reference follows the measured joints instead of pulling the arm back: q_ref
// is kept within max_error of q (further than that it is dragged along with q, and the integral
// stops growing: anti-windup), and it leaks toward q at `leak` per second, so what a push moved
// the arm by is not undone at the correction's full gain. The integral is bounded by
// max_integral.
//
// Gains are per joint: the stability bound of a position gain wrapped around a velocity loop is
// the loop's own torque filter (with a first-order filter of omega on the torque, K < omega), and
// libbarrett's wrist filters are 10/30/3 rad/s against 180 on the shoulder.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "online_behavior_selection/controllers/controller_parameter_table.h"

namespace obs_controllers {

// For a driver that only tracks joint velocities (the WAM: wam_node's jnt_vel_cmd), set
// position_gain to kVelocityLoopPositionGain (config/velocity_loop_controller.yaml). Off by
// default: on a driver that already integrates the stream into a position reference and tracks
// it (the simulator's robot.stream_servo position) a second integrator around it made the
// drawer task fail (doc/controllers.md, Velocity loop).
inline const std::vector<double> kVelocityLoopPositionGain = {6.0, 6.0, 6.0, 6.0, 4.0, 6.0, 1.0};

struct ReferenceTrackingParams {
  // 1/s per joint (chain order); an empty list (the default) or all zeros: the tracker is off
  // and the other lists are not used.
  std::vector<double> position_gain = parameters::defaults::reference_tracking_position_gain;
  // 1/s^2
  std::vector<double> integral_gain = parameters::defaults::reference_tracking_integral_gain;
  // rad
  std::vector<double> max_error = parameters::defaults::reference_tracking_max_error;
  // rad/s
  std::vector<double> max_integral = parameters::defaults::reference_tracking_max_integral;
  // 1/s, q_ref relaxes toward the measured joints at this rate
  double leak = parameters::defaults::reference_tracking_leak;
  // Share of the nominal command sent straight through (the rest reaches the arm through the
  // reference). Against a stiff contact the loop turns a commanded velocity into force at once
  // (its Cartesian damping, up to ~1000 N s/m along the shoulder's axes, times the speed), so a
  // force servo's 0.004 m/s per N fed through in full is a loop gain of ~4, and it rang; through
  // the reference it is the integral of the force error. 1: all of it (no reference lag).
  double feedforward = parameters::defaults::reference_tracking_feedforward;
};

// Empty if valid for a chain of dof joints; else "reference_tracking/<key> ...: <why>".
std::string validateTracking(const ReferenceTrackingParams& p, int dof);

class ReferenceTracker {
 public:
  explicit ReferenceTracker(const ReferenceTrackingParams& params);
  bool enabled() const { return enabled_; }
  // The next track() starts a new reference at the measured joints (after a hold, a stop).
  void reset() { active_ = false; }
  bool active() const { return active_; }
  // nominal: the joint velocities the controller and the safety chain ask for this tick (what the
  // reference integrates from now on); returns nominal plus the correction. now: seconds.
  Eigen::VectorXd track(const Eigen::VectorXd& q, const Eigen::VectorXd& nominal, double now);
  // The last track()'s command could not be sent in full (a speed cap scaled it down): its
  // integration step is taken back, so the integral does not wind up past what can be sent.
  void undoIntegration() { integral_ = last_integral_; }
  // q_ref - q after the last track(), and the integral's velocity (rad/s).
  const Eigen::VectorXd& error() const { return error_; }
  const Eigen::VectorXd& integral() const { return integral_; }
  const Eigen::VectorXd& reference() const { return reference_; }
  // A late tick (a pause in the stream) integrates at most this long.
  static constexpr double kMaxStep = 0.01;  // s

 private:
  Eigen::VectorXd kp_, ki_, max_error_, max_integral_;
  double leak_ = 0.0;
  double feedforward_ = 1.0;
  bool enabled_ = false;
  bool active_ = false;
  double last_time_ = 0.0;
  Eigen::VectorXd reference_, integral_, last_integral_, error_, last_nominal_;
};

}  // namespace obs_controllers
