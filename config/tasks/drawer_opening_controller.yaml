# Controller parameters of the drawer task, loaded over config/controller.yaml (launch/sim.launch;
# on the WAM: controller.launch overrides:=<this file>). doc/controllers.md explains each.
#
# The shipped defaults: uniform scaling to the joint velocity cap. Re-solving with the capped
# joints fixed (the ball task's setting) changed the drawer's IBVS paths, and two of two pushed
# episodes that succeed with the defaults failed (strong, seeds 1 and 2, session 12).
resolve_clamped_joints: false
