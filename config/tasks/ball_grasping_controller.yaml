# Controller parameters of the ball task, loaded over config/controller.yaml (launch/sim.launch;
# on the WAM: controller.launch overrides:=<this file>). doc/controllers.md explains each.
#
# The ball task's start pose has J2 near 0 (J1 and J3 nearly aligned). There the damped least
# squares with a constant lambda asked J1 and J3 for large opposite velocities; J1 and J3 wound
# up to their limits within 8 s and the pointing-down hand turned 90-180 degrees about its axis
# (ball seeds 1 and 3). Re-solving with the capped joints fixed (resolve_clamped_joints: true)
# limited that; the singularity-adaptive damping (dls_singular_region, config/controller.yaml,
# every task) removes the cause, and with it the re-solve is off: undisturbed seeds 1-3
# removed 2, 2, 3 balls (with the re-solve: 1, 0, 3).
resolve_clamped_joints: false

# Lockstep (simulator): a colour frame is acked only once the ball detector's detections of it
# have arrived here, so the tick after a frame servoes on them whatever the machine's load
# (doc/interfaces.md, Frames). Unused outside lockstep.
lockstep_detections_from: /ball_detector
