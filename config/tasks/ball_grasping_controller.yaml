# Controller parameters of the ball task, loaded over config/controller.yaml (launch/sim.launch;
# on the WAM: controller.launch overrides:=<this file>). doc/controllers.md explains each.
#
# The ball task's start pose has J2 near 0 (J1 and J3 nearly aligned). There the damped least
# squares asked J1 and J3 for large opposite velocities, and scaled down uniformly to the joint
# velocity cap the IBVS's whole motion became that spin: J1 and J3 wound up to their limits
# within 8 s, and the pointing-down hand then turned 90-180 degrees about its axis (ball seeds 1
# and 3, session 12). Re-solved with the capped joints fixed, J2 leaves the alignment.
resolve_clamped_joints: true
