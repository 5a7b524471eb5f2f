// IBVS: image-based visual servoing to a recorded goal view (ControllerCommand.IBVS). The vision
// (FeatureTracker, image thread) and the servo law (IbvsController) are in ibvs.h; this is the
// controller the core runs: the law in the tick, or the result of a servo-law thread of the
// caller's (TickInputs::ibvs_law_external), and a low-pass on the resulting twist.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "online_behavior_selection/controllers/controller.h"
#include "online_behavior_selection/controllers/ibvs.h"

namespace obs_controllers {

class IbvsServoController : public Controller {
 public:
  IbvsServoController(const IbvsParams& params, std::vector<std::shared_ptr<const GoalView>> views)
      : params_(params), views_(std::move(views)), law_(params) {}

  ControllerNeeds needs() const override { return {false, true}; }
  std::string checkCommand(const CommandSpec& cmd) const override;
  void starting(const CommandSpec& cmd, const ControlInput& input) override;
  ControlResult update(const ControlInput& input) override;
  void stopping() override { activation_.reset(); }
  // The law's parameters as IbvsController::setParams (the feature parameters must not change).
  void reconfigure(const CoreParams& params) override;
  double maxJointAcceleration() const override { return params_.max_joint_acceleration; }

  // The running activation, null while not running: what a servo-law thread computes for. Its
  // results (IbvsLawResult::activation_id) are used only while that activation runs.
  std::shared_ptr<const IbvsActivation> activation() const { return activation_; }

 private:
  int viewIndex(const std::string& view_id) const;
  // Low-pass of the twist (IbvsParams::twist_time_constant). Starts from the twist commanded on
  // the previous tick, so a switch into IBVS does not step the arm's velocity.
  Vector6d smooth(const Vector6d& raw, const ControlInput& input);

  IbvsParams params_;
  std::vector<std::shared_ptr<const GoalView>> views_;
  IbvsController law_;
  uint64_t activations_ = 0;  // counts starting(): the ids of the activations
  std::shared_ptr<const IbvsActivation> activation_;
  Vector6d twist_ = Vector6d::Zero();  // filter state of smooth()
  double twist_time_ = 0.0;
};

}  // namespace obs_controllers
