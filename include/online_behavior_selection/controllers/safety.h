// From a desired tool twist to safe joint velocities: contact force guard, workspace box,
// Cartesian speed cap, damped least squares through the Jacobian, joint-limit margin and joint
// velocity limits.
// Always applied, whatever controller produced the twist.
#pragma once

#include <Eigen/Core>
#include <limits>

#include "online_behavior_selection/controllers/kinematics.h"

namespace obs_controllers {

struct SafetyParams {
  double max_joint_velocity = 0.5;   // rad/s, additionally capped by each joint's URDF limit
  double max_linear_speed = 0.15;    // m/s at the tool origin
  double max_angular_speed = 0.5;    // rad/s
  double joint_limit_margin = 0.05;  // rad kept free before each URDF limit
  // A joint found inside its margin (a load deflected it past where the command stopped it) is
  // moved back out at this rate times its depth in the margin (1/s). 0 = off.
  double joint_limit_recovery_gain = 6.0;
  double dls_damping = 0.02;  // lambda of damped least squares (m, rad)
  // Singularity-adaptive damping: where the smallest singular value of J is below
  // dls_singular_region, lambda^2 grows by (1 - (sigma_min / region)^2) * dls_damping_max^2
  // (Nakamura & Hanafusa; Chiaverini). Near J2 = 0 (J1 and J3 nearly aligned) the constant
  // lambda let the DLS ask J1 and J3 for large opposite velocities that barely move the tool.
  // 0 = off. Shipped on for every task (ball seeds 1-3 and pushed drawer episodes).
  double dls_singular_region = 0.08;
  double dls_damping_max = 0.1;
  // Joint-limit avoidance in the null space: a joint within this of a URDF limit (rad) is moved
  // away at limit_avoidance_gain times its depth in the band (1/s), projected onto the
  // Jacobian's null space, so the tool twist is kept. Clamped at a limit, a joint's share of the
  // twist is lost (ball seeds 1 and 3: J1 and J3 wound up during the IBVS, and the
  // pointing-down hand turned about its axis). Alone it did not stop that wind-up, where the
  // null space was mostly the wrist; the adaptive damping does. 0 = off.
  double limit_avoidance_band = 0.4;
  double limit_avoidance_gain = 1.0;
  // A joint over its velocity cap or the margin ramp is fixed there and the twist solved again
  // with the others (up to dof passes), instead of one uniform scale for all joints. Off: on,
  // the drawer's IBVS paths changed and pushed drawer episodes were lost; for the ball task's
  // J1/J3 wind-up the adaptive damping above is the fix.
  bool resolve_clamped_joints = false;
  // Contact force guard: above this |F| (N) the tool stops pushing into the contact and backs
  // off along the force. 0 = off. When on, every controller needs a fresh wrench to move.
  double max_contact_force = 0.0;
  double force_backoff_speed = 0.02;  // m/s, away from the contact while the guard is active
  // Workspace box for the tool origin (base frame, m). Within workspace_band of a face the tool's
  // speed toward it ramps down to zero at the face; outside, it moves back in at no less than
  // workspace_recovery_gain times its distance out (1/s). Motion along a face stays free, and
  // rotation about the tool origin does not move it. The default (infinite) box is off.
  Eigen::Vector3d workspace_min =
      Eigen::Vector3d::Constant(-std::numeric_limits<double>::infinity());
  Eigen::Vector3d workspace_max =
      Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  double workspace_band = 0.05;
  double workspace_recovery_gain = 2.0;
  // Largest change of any joint's velocity command per second (rad/s^2). 0 = off, as shipped:
  // 4 rad/s^2 removed the undisturbed tool-speed overshoot but lost pushed drawer episodes
  // (doc/controllers.md). A stop (HOLD) is never ramped: it zeroes the command at once.
  double max_joint_acceleration = 0.0;
};

struct SaturationFlags {
  bool cartesian = false;       // the tool twist was scaled down to the speed cap
  bool joint_velocity = false;  // joint velocities were scaled down to their limits
  bool joint_limit = false;     // a joint near its limit was slowed, stopped or moved back out
  bool force_guard = false;     // the contact force was above the limit: pushing removed
  bool acceleration = false;    // the change since the last command was scaled down
  bool workspace = false;       // motion toward a face of the workspace box was slowed or reversed
  bool any() const {
    return cartesian || joint_velocity || joint_limit || force_guard || acceleration || workspace;
  }
};

class SafetyLimiter {
 public:
  SafetyLimiter(const JointLimits& limits, const SafetyParams& params);
  // New parameters from the next call on (the joint limits stay the URDF's).
  void setParams(const SafetyParams& params);

  // Contact force guard on a [v; w] twist (base axes), given the force the environment exerts on
  // the tool (base axes): at or below max_contact_force (or with the guard off) the twist is
  // unchanged; above it, the linear velocity component against the force (pushing into the
  // contact) is removed and force_backoff_speed along the force is added.
  Vector6d guardContactForce(const Vector6d& twist, const Eigen::Vector3d& force,
                             SaturationFlags* flags) const;
  bool forceGuardEnabled() const { return params_.max_contact_force > 0.0; }
  // Workspace box on a [v; w] twist (base axes, at the tool origin), per axis: at least
  // workspace_band from the faces the twist is unchanged; nearer, the component toward the face
  // is limited to max_linear_speed * room / band; outside, it is at least the recovery speed back
  // in (capped at max_linear_speed). An infinite box (the default) changes nothing.
  Vector6d limitWorkspace(const Eigen::Vector3d& tool_position, const Vector6d& twist,
                          SaturationFlags* flags) const;
  // The same box on the joint velocities the chain will send: where the tool motion J qdot goes
  // toward a face faster than limitWorkspace allows (the joint rules can bend the motion a twist
  // asked for), all of qdot is scaled down until it does not; outside the box, motion further
  // out stops the arm. The box wins over the joint-limit recovery. Clear of the band: unchanged.
  Eigen::VectorXd keepInWorkspace(const Eigen::Vector3d& tool_position, const Matrix6Xd& jacobian,
                                  const Eigen::VectorXd& qdot, SaturationFlags* flags) const;
  // Scales a [v; w] twist (base axes) down uniformly to the linear and angular caps.
  Vector6d capTwist(const Vector6d& twist, SaturationFlags* flags) const;
  // The same caps on the tool motion J qdot of joint velocities: all of qdot is scaled down by
  // one factor until neither cap is exceeded (for corrections added in joint space).
  Eigen::VectorXd capToolMotion(const Matrix6Xd& jacobian, const Eigen::VectorXd& qdot,
                                SaturationFlags* flags) const;
  // qdot = J^T (J J^T + lambda^2 I)^-1 twist, lambda^2 = dampingAt(J) or as given.
  Eigen::VectorXd dampedLeastSquares(const Matrix6Xd& jacobian, const Vector6d& twist) const;
  Eigen::VectorXd dampedLeastSquares(const Matrix6Xd& jacobian, const Vector6d& twist,
                                     double lambda_squared) const;
  // All joints are scaled by one factor so that none exceeds its velocity limit (keeps the
  // direction of motion). Then, within 2*margin of a limit the speed toward it ramps down to zero
  // at limit - margin; inside the margin the joint moves away at no less than
  // joint_limit_recovery_gain * depth (faster motion away stays allowed).
  Eigen::VectorXd limitJoints(const Eigen::VectorXd& q, const Eigen::VectorXd& qdot,
                              SaturationFlags* flags) const;
  // Joint velocities moving the joints within limit_avoidance_band of a limit away from it,
  // projected onto the null space of J (the tool does not move); zero when off or all clear.
  Eigen::VectorXd limitAvoidance(const Eigen::VectorXd& q, const Matrix6Xd& jacobian) const;
  // DLS of the twist plus limitAvoidance; with resolve_clamped_joints, a joint that the
  // per-joint rules would clamp is fixed at its clamped velocity and the twist is solved again
  // without it (up to dof passes), so the other joints keep the twist where they can.
  Eigen::VectorXd resolveWithLimits(const Eigen::VectorXd& q, const Matrix6Xd& jacobian,
                                    const Vector6d& twist) const;
  // The whole chain: force guard (if contact_force is given), workspace box (if tool_position
  // is given; after the guard, so that a back-off cannot leave the box), cap, resolveWithLimits,
  // limitJoints, keepInWorkspace. Non-finite input gives zeros. ControllerCore always passes the
  // tool position.
  Eigen::VectorXd toJointVelocities(const Eigen::VectorXd& q, const Matrix6Xd& jacobian,
                                    const Vector6d& twist, SaturationFlags* flags,
                                    const Eigen::Vector3d* contact_force = nullptr,
                                    const Eigen::Vector3d* tool_position = nullptr) const;

  // The step from `previous` to `qdot` scaled down (one factor for all joints, so the step keeps
  // its direction) to at most max_joint_acceleration * dt on every joint; dt is clamped to
  // [0, kMaxAccelerationStep] so that a late tick cannot jump. Off: qdot unchanged.
  Eigen::VectorXd limitAcceleration(const Eigen::VectorXd& previous, const Eigen::VectorXd& qdot,
                                    double dt, SaturationFlags* flags) const {
    return limitAcceleration(previous, qdot, dt, params_.max_joint_acceleration, flags);
  }
  // The same with the limit given (rad/s^2; <= 0 = off).
  Eigen::VectorXd limitAcceleration(const Eigen::VectorXd& previous, const Eigen::VectorXd& qdot,
                                    double dt, double max_acceleration,
                                    SaturationFlags* flags) const;
  static constexpr double kMaxAccelerationStep = 0.01;  // s, five 500 Hz periods
  // Singular values of J below this (m or rad per rad) count as null space for limit avoidance.
  static constexpr double kNullSpaceSingularValue = 1e-3;
  // m/s of tool motion toward a face that keepInWorkspace lets pass (rounding of J qdot).
  static constexpr double kWorkspaceSpeedTolerance = 1e-9;

  // lambda^2 for a Jacobian whose J J^T has smallest eigenvalue sigma_min^2.
  double dampingSquared(double sigma_min_squared) const;
  // lambda^2 for this Jacobian (dampingSquared of its sigma_min^2).
  double dampingAt(const Matrix6Xd& jacobian) const;

  const Eigen::VectorXd& velocityLimits() const { return velocity_limits_; }

 private:
  // qdot_i after the per-joint rules of limitJoints (velocity cap, ramp toward the limit,
  // recovery inside the margin).
  double clampToLimit(const Eigen::VectorXd& q, int i, double v) const;
  // 1 at least workspace_band from the face that motion at `speed` along `axis` heads for,
  // falling to 0 at the face and beyond it.
  double workspaceRamp(int axis, double position, double speed) const;

  JointLimits limits_;
  SafetyParams params_;
  Eigen::VectorXd velocity_limits_;
};

}  // namespace obs_controllers
