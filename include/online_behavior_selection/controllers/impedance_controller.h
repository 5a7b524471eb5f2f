// IMPEDANCE: admittance-style impedance with force servoing (ControllerCommand.IMPEDANCE).
#pragma once

#include <string>
#include <vector>

#include "online_behavior_selection/controllers/controller.h"
#include "online_behavior_selection/controllers/motion_common.h"

namespace obs_controllers {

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
class ImpedanceController : public Controller {
 public:
  explicit ImpedanceController(const ImpedanceParams& params) : params_(params) {}

  // Controller: needs the wrench; center_on_ball reads the fresh ball detections
  // (BallServoParams::detection_timeout, ball_radius).
  ControllerNeeds needs() const override { return {true, false}; }
  std::string checkCommand(const CommandSpec& cmd) const override {
    return checkMotionCommand(cmd, true);
  }
  void starting(const CommandSpec& cmd, const ControlInput& input) override {
    activate(cmd, input.state, input.in.now);
  }
  ControlResult update(const ControlInput& input) override;
  void reconfigure(const CoreParams& params) override;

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
  // center_on_ball: detections older than this are not followed; radius for depth from size
  double detection_timeout_ = BallServoParams().detection_timeout;
  double ball_radius_ = BallServoParams().ball_radius;
  CommandSpec cmd_;
  double activated_at_ = 0.0;
  double last_compute_ = 0.0;       // the previous compute's now: integrates center_on_contact
  double centred_ = 0.0;            // m, center_on_contact's lateral moves of the rest place so far
  bool centring_released_ = false;  // the motion has started and the centring's lead is given back
  Vector6d stiffness_ = Vector6d::Zero();
  Eigen::Isometry3d anchor_ = Eigen::Isometry3d::Identity();
};

}  // namespace obs_controllers
