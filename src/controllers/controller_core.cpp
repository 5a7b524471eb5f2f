#include "online_behavior_selection/controllers/controller_core.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace obs_controllers {
namespace {

std::string age(const char* what, double seconds) {
  std::ostringstream s;
  s.precision(3);
  s << what << " stale (" << seconds << " s old)";
  return s.str();
}

}  // namespace

ControllerCore::ControllerCore(const ArmKinematics& kinematics, const CoreParams& params,
                               std::vector<std::shared_ptr<const GoalView>> views)
    : kinematics_(kinematics),
      params_(params),
      safety_(kinematics.limits(), params.safety),
      views_(std::move(views)),
      impedance_(params.impedance),
      ball_(params.ball, params.impedance),
      ibvs_(params.ibvs),
      tracker_(params.tracking) {}

void ControllerCore::setParams(const CoreParams& params) {
  const ReferenceTrackingParams tracking = params_.tracking;  // the tracker's, unchanged
  params_ = params;
  params_.tracking = tracking;
  safety_.setParams(params_.safety);
  impedance_.setParams(params_.impedance);
  ball_.setParams(params_.ball, params_.impedance);
  ibvs_.setParams(params_.ibvs);
}

int ControllerCore::viewIndex(const std::string& view_id) const {
  for (size_t i = 0; i < views_.size(); ++i)
    if (views_[i]->id == view_id) return static_cast<int>(i);
  return -1;
}

void ControllerCore::select(const CommandSpec& cmd) {
  // The old controller is stopped here, before anything of the new one runs.
  selected_type_ = kHold;
  activation_pending_ = false;
  ibvs_activation_.reset();
  ++activation_id_;  // results computed for the old controller are now foreign
  command_ = cmd;
  have_command_ = true;
  command_problem_ =
      validateCommand(cmd, [this](const std::string& id) { return viewIndex(id) >= 0; });
  if (!command_problem_.empty()) {
    command_problem_ = "bad command: " + command_problem_;
    return;
  }
  if (cmd.type == kHold) {
    command_problem_ = "HOLD selected" + (cmd.reason.empty() ? "" : ": " + cmd.reason);
    return;
  }
  selected_type_ = cmd.type;
  activation_pending_ = true;
}

std::string ControllerCore::staleReason(const TickInputs& in) const {
  if (!in.q) return "no valid joint_states yet";
  if (in.now - in.joint_time > params_.joint_state_timeout)
    return age("joint_states", in.now - in.joint_time);
  if (params_.command_timeout > 0.0 && in.now - in.command_time > params_.command_timeout)
    return age("command", in.now - in.command_time);
  // The contact force guard (safety.h) needs the wrench whatever the controller.
  if (selected_type_ == kImpedance || selected_type_ == kBallServo || safety_.forceGuardEnabled()) {
    if (!in.wrench) return "no valid wrench yet";
    if (in.now - in.wrench_time > params_.wrench_timeout)
      return age("wrench", in.now - in.wrench_time);
  }
  if (selected_type_ == kIbvs) {
    if (!in.camera) return "no camera_info";
    if (!in.have_image) return "no valid colour+depth images yet";
    if (in.now - in.image_time > params_.image_timeout)
      return age("images", in.now - in.image_time);
  }
  return "";
}

Vector6d ControllerCore::smoothIbvsTwist(const Vector6d& raw, double now) {
  const double tau = params_.ibvs.twist_time_constant;
  if (!ibvs_twist_primed_) {
    ibvs_twist_ = last_twist_;
    ibvs_twist_time_ = now;
    ibvs_twist_primed_ = true;
  }
  if (tau <= 0.0) return raw;
  const double dt = std::clamp(now - ibvs_twist_time_, 0.0, tau);
  ibvs_twist_time_ = now;
  ibvs_twist_ += dt / (tau + dt) * (raw - ibvs_twist_);
  return ibvs_twist_;
}

TickOutput ControllerCore::holdOutput(const std::string& reason) {
  last_twist_.setZero();
  last_qdot_.setZero(kinematics_.dof());  // a stop is never ramped
  ibvs_twist_primed_ = false;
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
    if (activation_pending_) {
      if (selected_type_ == kImpedance) impedance_.activate(command_, state_, in.now);
      if (selected_type_ == kBallServo) ball_.activate(command_);
      if (selected_type_ == kIbvs) {
        ball_.forgetHeading();
        const int index = viewIndex(command_.target_view);
        ibvs_.activate(command_, index, views_[index]);
        auto activation = std::make_shared<IbvsActivation>();
        activation->id = activation_id_;
        activation->view_index = index;
        activation->command = command_;
        ibvs_activation_ = activation;
        ibvs_twist_primed_ = false;
      }
      activation_pending_ = false;
    }
    ControlResult result;
    if (selected_type_ == kImpedance) {
      std::vector<Eigen::Vector3d> balls_base;
      const bool fresh_balls = command_.center_on_ball && in.balls &&
                               in.now - in.balls->time <= params_.ball.detection_timeout;
      if (fresh_balls)
        balls_base = ballCentresInBase(state_, *in.balls, in.camera, params_.ball.ball_radius);
      result = impedance_.compute(state_, *in.wrench, in.now, fresh_balls ? &balls_base : nullptr);
    }
    if (selected_type_ == kBallServo)
      result = ball_.compute(state_, *in.wrench, in.balls, in.camera, in.now);
    if (selected_type_ == kIbvs) {
      if (!in.ibvs_law_external) {
        result = ibvs_.compute(state_, in.features, in.now);
      } else if (!in.ibvs_law || in.ibvs_law->activation_id != activation_id_) {
        result.hold_reason = "IBVS: servo law not computed yet";
      } else if (in.now - in.ibvs_law->time > params_.ibvs.law_timeout) {
        result.hold_reason = age("IBVS servo law", in.now - in.ibvs_law->time);
      } else {
        result = IbvsController::toTwist(state_, *in.ibvs_law);
      }
      if (result.hold_reason.empty()) result.twist = smoothIbvsTwist(result.twist, in.now);
    }
    if (!result.hold_reason.empty()) {
      out = holdOutput(result.hold_reason);
    } else {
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
      // The IBVS has a ramp of its own (IbvsParams::max_joint_acceleration); a switch away from
      // it is not ramped by it, since the new controller's limit applies.
      const double ramp = selected_type_ == kIbvs && params_.ibvs.max_joint_acceleration > 0.0
                              ? params_.ibvs.max_joint_acceleration
                              : params_.safety.max_joint_acceleration;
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
  }
  if (out.holding) holdPose(in, &out);
  last_tick_time_ = in.now;
  out.switched = switched;
  return out;
}

}  // namespace obs_controllers
