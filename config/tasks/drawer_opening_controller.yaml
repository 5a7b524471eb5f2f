# Controller parameters of the drawer task, loaded over config/controller.yaml (launch/sim.launch;
# on the WAM: controller.launch overrides:=<this file>). doc/controllers.md explains each.
#
# The shipped defaults: uniform scaling to the joint velocity cap. Re-solving with the capped
# joints fixed (the ball task's setting) changed the drawer's IBVS paths, and two of two pushed
# episodes that succeed with the defaults failed (strong, seeds 1 and 2).
resolve_clamped_joints: false
# The IBVS's outlier test stays the fundamental matrix here. With the PnP test (the default, for
# the ball task's moved balls) the IBVS reached the pre-grasp view sooner, but
# the approach met the plate elsewhere and the contact phase cycled between pregrasp and
# front-plate contact: undisturbed seed 1 opened at 48.5 s (16.8 s before), light seed 1 failed
# (24.0 s before). The contact phase was tuned on the fundamental matrix's arrival poses.
ibvs:
  outlier_check: fundamental
  # Joint ramp while the IBVS runs. In the first seconds of ibvs_to_pregrasp the
  # pan reversed several times a second and, near the wrist singularity, J5 and J7 with it
  # (-0.41 to +0.35 rad/s within 50 ms); the driver's servo overshot those reversals to a
  # measured 0.30 m/s tool speed, the full run's undisturbed tool_speed entries. At 4 rad/s^2
  # the undisturbed peaks were 0.19-0.21 m/s (seeds 8, 14) and strong seed 1 opened; at 3,
  # 0.15-0.16 m/s but strong seed 1 cycled after the hold; at 6, 0.24 m/s. The contact
  # controllers are not ramped (a ramp on them lost pushed episodes: doc/controllers.md).
  max_joint_acceleration: 4.0
# Constant damped least squares (lambda 0.02), no adaptive damping. The drawer's reach to the
# plate comes near the wrist singularity (J6 -0.09 to 0.04, J5 and J7 nearly aligned, where
# sigma_min is lowest): undisturbed seed 7 ran at sigma_min 0.03-0.05 from 5 to 28 s, and the
# adaptive damping (the ball task's fix for J1/J3 at its start) raised lambda to 0.08-0.096. The
# contact phase then cycled between pregrasp and front-plate contact: undisturbed seeds 7 and 8
# did not open in 45 s; with this, 23.1 and 25.7 s (bag_analysis jacobian-conditioning on
# the seed-7 bag).
dls_damping_max: 0.0
