#include "online_behavior_selection/controllers/controller_core.h"

#include <algorithm>
#include <cmath>

namespace obs_controllers {

ControllerCore::ControllerCore(const ArmKinematics& kinematics, const CoreParams& params,
                               std::vector<std::shared_ptr<const GoalView>> views,
                               const ControllerRegistry& registry)
    : kinematics_(kinematics),
      params_(params),
      safety_(kinematics.limits(), params.safety),
      views_(std::move(views)),
      registry_(registry),
      tracker_(params.tracking) {
  const ControllerContext context{kinematics_, params_, views_};
  for (const ControllerRegistry::Entry& entry : registry_.entries())
    controllers_[entry.type] = entry.make(context);
}

void ControllerCore::setParams(const CoreParams& params) {
  const ReferenceTrackingParams tracking = params_.tracking;  // the tracker's, unchanged
  params_ = params;
  params_.tracking = tracking;
  safety_.setParams(params_.safety);
  for (auto& [type, controller] : controllers_) controller->reconfigure(params_);
}

int ControllerCore::viewIndex(const std::string& view_id) const {
  for (size_t i = 0; i < views_.size(); ++i)
    if (views_[i]->id == view_id) return static_cast<int>(i);
  return -1;
}

std::shared_ptr<const IbvsActivation> ControllerCore::ibvsActivation() const {
  const auto* ibvs = selectedAs<IbvsServoController>();
  return ibvs ? ibvs->activation() : nullptr;
}

int ControllerCore::activeViewIndex() const {
  const auto activation = ibvsActivation();
  return activation ? activation->view_index : -1;
}

void ControllerCore::select(const CommandSpec& cmd) {
  // The old controller is stopped here, before anything of the new one runs (one that was
  // selected but never started has nothing to stop).
  if (selected_ && !activation_pending_) selected_->stopping();
  selected_ = nullptr;
  selected_type_ = kHold;
  activation_pending_ = false;
  command_ = cmd;
  have_command_ = true;
  const auto found = controllers_.find(cmd.type);
  Controller* controller = found == controllers_.end() ? nullptr : found->second.get();
  // HOLD may carry a negative inflation: "keep the hand as it is" (msg/ControllerCommand.msg).
  const bool keep_hand = cmd.type == kHold && cmd.hand_inflation < 0.0;
  if (cmd.type != kHold && !controller)
    command_problem_ = "unknown controller type " + std::to_string(cmd.type);
  else if (!std::isfinite(cmd.hand_inflation) ||
           (!keep_hand && (cmd.hand_inflation < 0.0 || cmd.hand_inflation > 1.0)))
    command_problem_ = "hand_inflation " + formatNumber(cmd.hand_inflation) + " outside [0, 1]";
  else
    command_problem_ = controller ? controller->checkCommand(cmd) : "";
  if (!command_problem_.empty()) {
    command_problem_ = "bad command: " + command_problem_;
    return;
  }
  if (cmd.type == kHold) {
    command_problem_ = "HOLD selected" + (cmd.reason.empty() ? "" : ": " + cmd.reason);
    return;
  }
  selected_type_ = cmd.type;
  selected_ = controller;
  activation_pending_ = true;
}

std::string ControllerCore::staleReason(const TickInputs& in) const {
  if (!in.q) return "no valid joint_states yet";
  if (in.now - in.joint_time > params_.joint_state_timeout)
    return staleReasonText("joint_states", in.now - in.joint_time);
  if (params_.command_timeout > 0.0 && in.now - in.command_time > params_.command_timeout)
    return staleReasonText("command", in.now - in.command_time);
  const ControllerNeeds needs = selected_->needs();
  // The contact force guard (safety.h) needs the wrench whatever the controller.
  if (needs.wrench || safety_.forceGuardEnabled()) {
    if (!in.wrench) return "no valid wrench yet";
    if (in.now - in.wrench_time > params_.wrench_timeout)
      return staleReasonText("wrench", in.now - in.wrench_time);
  }
  if (needs.images) {
    if (!in.camera) return "no camera_info";
    if (!in.have_image) return "no valid colour+depth images yet";
    if (in.now - in.image_time > params_.image_timeout)
      return staleReasonText("images", in.now - in.image_time);
  }
  return "";
}

TickOutput ControllerCore::holdOutput(const std::string& reason) {
  last_twist_.setZero();
  last_qdot_.setZero(kinematics_.dof());  // a stop is never ramped
  TickOutput out;
  out.qdot = Eigen::VectorXd::Zero(kinematics_.dof());
  out.hand_inflation = hand_inflation_;  // holding never drops what the hand holds
  out.holding = true;
  out.hold_reason = reason;
  out.type = selected_type_;
  out.sequence = command_.sequence;
  out.controller = command_.controller;
  return out;
}

void ControllerCore::holdPose(const TickInputs& in, TickOutput* out) {
  // Without fresh joint states there is nothing to hold against: zeros, and the next motion
  // starts a new reference where the arm is then.
  const bool fresh_joints = in.q && in.q->size() == kinematics_.dof() && in.q->allFinite() &&
                            in.now - in.joint_time <= params_.joint_state_timeout;
  if (!tracker_.enabled() || !tracker_.active() || !fresh_joints) {
    tracker_.reset();
    return;
  }
  // On a velocity loop zeros do not hold the arm: a load or a push moves it and nothing brings
  // it back (the driver's own hold comes only after 0.3 s without commands). So a hold holds the
  // reference, as a driver that integrates the stream does while it gets zeros: nothing of any
  // controller is sent, only the correction toward where the commands had taken the arm.
  const Eigen::Isometry3d tool = kinematics_.toolPose(*in.q);
  const Matrix6Xd jacobian = kinematics_.toolJacobian(*in.q);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(kinematics_.dof());
  Eigen::VectorXd qdot = tracker_.track(*in.q, zero, in.now);
  SaturationFlags capped;
  qdot = safety_.capToolMotion(jacobian, qdot, &capped);
  qdot = safety_.limitJoints(*in.q, qdot, &capped);
  if (capped.cartesian || capped.joint_velocity) tracker_.undoIntegration();
  qdot = safety_.keepInWorkspace(tool.translation(), jacobian, qdot, &capped);
  if (!qdot.allFinite()) qdot.setZero();
  out->qdot = qdot;
}

TickOutput ControllerCore::tick(const TickInputs& in) {
  bool switched = false;
  if (in.command && (!have_command_ || !sameSelection(*in.command, command_))) {
    select(*in.command);
    switched = true;
  }
  TickOutput out;
  if (!have_command_) {
    out = holdOutput("no command yet");
  } else if (!command_problem_.empty()) {
    out = holdOutput(command_problem_);
  } else if (const std::string stale = staleReason(in); !stale.empty()) {
    out = holdOutput(stale);
  } else {
    state_.q = *in.q;
    state_.tool = kinematics_.toolPose(state_.q);
    state_.camera = state_.tool * kinematics_.toolToCamera();
    const ControlInput input{in, state_, last_twist_, !activation_pending_ && !last_held_};
    if (activation_pending_) {
      for (auto& [type, controller] : controllers_)
        if (controller.get() != selected_) controller->peerStarting(selected_type_);
      selected_->starting(command_, input);
      activation_pending_ = false;
    }
    const ControlResult result = selected_->update(input);
    if (!result.hold_reason.empty())
      out = holdOutput(result.hold_reason);
    else
      runSafely(in, result, &out);
  }
  if (out.holding) holdPose(in, &out);
  last_held_ = out.holding;
  last_tick_time_ = in.now;
  out.switched = switched;
  return out;
}

void ControllerCore::runSafely(const TickInputs& in, const ControlResult& result,
                               TickOutput* out_ptr) {
  TickOutput& out = *out_ptr;
  hand_inflation_ = command_.hand_inflation;
  out.holding = false;
  out.type = selected_type_;
  out.sequence = command_.sequence;
  out.controller = command_.controller;
  out.hand_inflation = hand_inflation_;
  out.error_norm = result.error_norm;
  Eigen::Vector3d force_base = Eigen::Vector3d::Zero();  // environment on tool, base axes
  if (safety_.forceGuardEnabled()) force_base = state_.tool.linear() * in.wrench->head<3>();
  const Eigen::Vector3d tool_position = state_.tool.translation();
  const Matrix6Xd jacobian = kinematics_.toolJacobian(state_.q);  // once per tick
  const Eigen::VectorXd wanted = safety_.toJointVelocities(
      state_.q, jacobian, result.twist, &out.saturation,
      safety_.forceGuardEnabled() ? &force_base : nullptr, &tool_position);
  if (last_qdot_.size() != wanted.size()) last_qdot_.setZero(wanted.size());
  // A controller may ramp its joints with a limit of its own (the IBVS's); a switch away from it
  // is not ramped by it, since the new controller's limit applies.
  const double own_ramp = selected_->maxJointAcceleration();
  const double ramp = own_ramp > 0.0 ? own_ramp : params_.safety.max_joint_acceleration;
  out.qdot = safety_.limitAcceleration(last_qdot_, wanted, in.now - last_tick_time_, ramp,
                                       &out.saturation);
  last_qdot_ = out.qdot;
  // The joint reference for velocity-loop drivers (reference_tracking.h). Not while the
  // contact force guard acts: its back-off must not be fought by a reference held in the
  // contact, which starts anew where the guard leaves the arm.
  bool corrected = false;
  if (tracker_.enabled()) {
    if (out.saturation.force_guard) {
      tracker_.reset();
    } else {
      out.qdot = tracker_.track(state_.q, out.qdot, in.now);
      SaturationFlags capped;
      out.qdot = safety_.capToolMotion(jacobian, out.qdot, &capped);
      out.qdot = safety_.limitJoints(state_.q, out.qdot, &capped);
      if (capped.cartesian || capped.joint_velocity) tracker_.undoIntegration();
      out.saturation.cartesian |= capped.cartesian;
      out.saturation.joint_velocity |= capped.joint_velocity;
      out.saturation.joint_limit |= capped.joint_limit;
      corrected = true;
    }
  }
  // A ramped command can keep a joint moving toward its limit for a few ticks, and the
  // tracker's correction is added in joint space, so the joint-limit margin and the
  // workspace box are applied again after them (only then: otherwise the command is the
  // one toJointVelocities already limited). They win over the ramp and the correction.
  if (out.saturation.acceleration || corrected) {
    out.qdot = safety_.limitJoints(state_.q, out.qdot, &out.saturation);
    out.qdot = safety_.keepInWorkspace(tool_position, jacobian, out.qdot, &out.saturation);
  }
  if (!out.qdot.allFinite()) out.qdot.setZero(wanted.size());
  last_twist_ = result.twist;
}

}  // namespace obs_controllers
