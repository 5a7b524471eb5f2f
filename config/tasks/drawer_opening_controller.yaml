# Controller parameters of the drawer task, loaded over config/controller.yaml (launch/sim.launch;
# on the WAM: controller.launch overrides:=<this file>). doc/controllers.md explains each.
#
# The shipped defaults: uniform scaling to the joint velocity cap. Re-solving with the capped
# joints fixed (the ball task's setting) changed the drawer's IBVS paths, and two of two pushed
# episodes that succeed with the defaults failed (strong, seeds 1 and 2, session 12).
resolve_clamped_joints: false
# The IBVS's outlier test stays the fundamental matrix here. With the PnP test (the default since
# session 14, for the ball task's moved balls) the IBVS reached the pre-grasp view sooner, but
# the approach met the plate elsewhere and the contact phase cycled between pregrasp and
# front-plate contact: undisturbed seed 1 opened at 48.5 s (16.8 s before), light seed 1 failed
# (24.0 s before). The contact phase was tuned on the fundamental matrix's arrival poses.
ibvs:
  outlier_check: fundamental
