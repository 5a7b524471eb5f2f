// The controller core: one tick = pick up a new command (the old controller stops first), check
// input freshness against what the selected controller needs, run exactly that controller, make
// its twist safe. Which controller a command type runs is the registry's (controller_registry.h);
// the core itself knows only HOLD. Single-threaded: the caller passes snapshots of the latest
// inputs; times are seconds on one clock of the caller's choice.
#pragma once

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "online_behavior_selection/controllers/controller.h"
#include "online_behavior_selection/controllers/controller_registry.h"
#include "online_behavior_selection/controllers/ibvs.h"
#include "online_behavior_selection/controllers/ibvs_controller.h"
#include "online_behavior_selection/controllers/reference_tracking.h"
#include "online_behavior_selection/controllers/safety.h"
#include "online_behavior_selection/controllers/types.h"

namespace obs_controllers {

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
  // One controller of every type in registry is built here (ControllerContext).
  ControllerCore(const ArmKinematics& kinematics, const CoreParams& params,
                 std::vector<std::shared_ptr<const GoalView>> views,
                 const ControllerRegistry& registry = ControllerRegistry::builtin());

  TickOutput tick(const TickInputs& in);

  // Parameters changed while running (the nodelet's dynamic_reconfigure), used from the next
  // tick on; the running controller and its state are kept. Everything in params applies except
  // tracking (the joint reference keeps the parameters it was built with) and the IBVS feature
  // parameters, which must be unchanged (IbvsController::setParams). Not thread-safe: call
  // between ticks, from the thread that ticks.
  void setParams(const CoreParams& params);
  const CoreParams& params() const { return params_; }

  // The selected controller (null while HOLD or the command is unusable) if it is a T.
  template <typename T>
  const T* selectedAs() const {
    return dynamic_cast<const T*>(selected_);
  }
  // The running IBVS activation, null unless IBVS is active (for an external servo-law thread).
  std::shared_ptr<const IbvsActivation> ibvsActivation() const;
  // View the image thread should track (-1: none); set while IBVS runs.
  int activeViewIndex() const;
  // The joint reference kept for joint-velocity drivers (reference_tracking.h).
  const ReferenceTracker& tracker() const { return tracker_; }
  int viewIndex(const std::string& view_id) const;
  const std::vector<std::shared_ptr<const GoalView>>& views() const { return views_; }
  int dof() const { return kinematics_.dof(); }
  ArmKinematics& kinematics() { return kinematics_; }
  // "HOLD", the registered name of a type, or "UNKNOWN".
  const char* typeName(int type) const { return registry_.name(type); }

 private:
  void select(const CommandSpec& cmd);
  std::string staleReason(const TickInputs& in) const;
  TickOutput holdOutput(const std::string& reason);
  // While holding with the joint reference on (reference_tracking.h): the correction toward
  // the reference instead of zeros; off, or without fresh joint states, zeros.
  void holdPose(const TickInputs& in, TickOutput* out);
  // The selected controller's twist made safe: joint velocities, ramp, the joint reference.
  void runSafely(const TickInputs& in, const ControlResult& result, TickOutput* out);

  ArmKinematics kinematics_;
  CoreParams params_;
  SafetyLimiter safety_;
  std::vector<std::shared_ptr<const GoalView>> views_;
  ControllerRegistry registry_;
  std::map<int, std::unique_ptr<Controller>> controllers_;  // by type, one of each registered
  ReferenceTracker tracker_;

  bool have_command_ = false;
  CommandSpec command_;              // last command received (valid or not)
  int selected_type_ = kHold;        // controller chosen for command_ (HOLD if invalid)
  Controller* selected_ = nullptr;   // its instance (null for HOLD)
  std::string command_problem_;      // why command_ cannot run, empty if it can
  bool activation_pending_ = false;  // selected but not yet started (needs a fresh state)
  double hand_inflation_ = 0.0;
  RobotState state_;
  Vector6d last_twist_ = Vector6d::Zero();  // tool twist commanded last tick (0 while holding)
  bool last_held_ = true;                   // the last tick held
  // Joint velocities asked for last tick before the tracker's correction (0 while holding) and
  // that tick's time: the acceleration limit ramps from them.
  Eigen::VectorXd last_qdot_;
  double last_tick_time_ = 0.0;
};

}  // namespace obs_controllers
