// The controller core: one tick = pick up a new command (the old controller stops first), check
// input freshness, run exactly one controller, make its twist safe. Single-threaded: the caller
// passes snapshots of the latest inputs; times are seconds on one clock of the caller's choice.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "online_behavior_selection/controllers/ibvs.h"
#include "online_behavior_selection/controllers/motion_controllers.h"
#include "online_behavior_selection/controllers/reference_tracking.h"
#include "online_behavior_selection/controllers/safety.h"
#include "online_behavior_selection/controllers/types.h"

namespace obs_controllers {

// Latest inputs; a null pointer means "never received" (or rejected since start).
struct TickInputs {
  double now = 0;
  const Eigen::VectorXd* q = nullptr;  // chain order
  double joint_time = 0;
  const Vector6d* wrench = nullptr;  // tool frame, environment on tool
  double wrench_time = 0;
  const CommandSpec* command = nullptr;
  double command_time = 0;
  const BallDetectionSet* balls = nullptr;
  const FeatureSnapshot* features = nullptr;
  const CameraIntrinsics* camera = nullptr;  // from camera_info
  bool have_image = false;                   // a valid colour+depth pair was received
  double image_time = 0;
  // IBVS servo law computed outside the tick (a thread of its own, see ibvsActivation()). If
  // ibvs_law_external is false the tick runs the law itself.
  bool ibvs_law_external = false;
  const IbvsLawResult* ibvs_law = nullptr;
};

struct TickOutput {
  Eigen::VectorXd qdot;
  double hand_inflation = 0.0;
  bool holding = true;
  std::string hold_reason;
  SaturationFlags saturation;
  double error_norm = 0.0;
  int type = kHold;  // the selected controller (HOLD if none valid)
  uint32_t sequence = 0;
  std::string controller;
  bool switched = false;  // this tick started a new controller
};

class ControllerCore {
 public:
  ControllerCore(const ArmKinematics& kinematics, const CoreParams& params,
                 std::vector<std::shared_ptr<const GoalView>> views);

  TickOutput tick(const TickInputs& in);

  // Parameters changed while running (the nodelet's dynamic_reconfigure), used from the next
  // tick on; the running controller and its state are kept. Everything in params applies except
  // tracking (the joint reference keeps the parameters it was built with) and the IBVS feature
  // parameters, which must be unchanged (IbvsController::setParams). Not thread-safe: call
  // between ticks, from the thread that ticks.
  void setParams(const CoreParams& params);
  const CoreParams& params() const { return params_; }

  // View the image thread should track (-1: none); set when IBVS is selected.
  int activeViewIndex() const { return ibvs_activation_ ? ibvs_activation_->view_index : -1; }
  // The joint reference kept for joint-velocity drivers (reference_tracking.h).
  const ReferenceTracker& tracker() const { return tracker_; }
  // The running IBVS activation, null unless IBVS is active (for an external servo-law thread).
  std::shared_ptr<const IbvsActivation> ibvsActivation() const { return ibvs_activation_; }
  int viewIndex(const std::string& view_id) const;
  const std::vector<std::shared_ptr<const GoalView>>& views() const { return views_; }
  int dof() const { return kinematics_.dof(); }
  ArmKinematics& kinematics() { return kinematics_; }

 private:
  void select(const CommandSpec& cmd);
  std::string staleReason(const TickInputs& in) const;
  TickOutput holdOutput(const std::string& reason);
  // While holding with the joint reference on (reference_tracking.h): the correction toward
  // the reference instead of zeros; off, or without fresh joint states, zeros.
  void holdPose(const TickInputs& in, TickOutput* out);
  // Low-pass of the IBVS twist; starts from the twist commanded on the previous tick, so a
  // switch into IBVS does not step the arm's velocity.
  Vector6d smoothIbvsTwist(const Vector6d& raw, double now);

  ArmKinematics kinematics_;
  CoreParams params_;
  SafetyLimiter safety_;
  std::vector<std::shared_ptr<const GoalView>> views_;
  ImpedanceController impedance_;
  BallServoController ball_;
  IbvsController ibvs_;
  ReferenceTracker tracker_;

  bool have_command_ = false;
  CommandSpec command_;              // last command received (valid or not)
  int selected_type_ = kHold;        // controller chosen for command_ (HOLD if invalid)
  std::string command_problem_;      // why command_ cannot run, empty if it can
  bool activation_pending_ = false;  // selected but not yet anchored (needs a fresh state)
  double hand_inflation_ = 0.0;
  RobotState state_;
  uint64_t activation_id_ = 0;
  std::shared_ptr<const IbvsActivation> ibvs_activation_;
  Vector6d last_twist_ = Vector6d::Zero();  // tool twist commanded last tick (0 while holding)
  // Joint velocities asked for last tick before the tracker's correction (0 while holding) and
  // that tick's time: the acceleration limit ramps from them.
  Eigen::VectorXd last_qdot_;
  double last_tick_time_ = 0.0;
  Vector6d ibvs_twist_ = Vector6d::Zero();  // filter state of smoothIbvsTwist
  double ibvs_twist_time_ = 0.0;
  bool ibvs_twist_primed_ = false;
};

}  // namespace obs_controllers
