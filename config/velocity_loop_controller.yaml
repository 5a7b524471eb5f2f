# Controller parameters for a driver that only tracks joint velocities: a WAM on wam_node
# (jnt_vel_cmd -> libbarrett's Wam::trackReferenceSignal: a PD on the low-passed joint velocity,
# a low-pass on its torque, gravity compensation; no position loop) or the simulator's
# robot.stream_servo velocity_loop, which models it. Loaded over config/controller.yaml (and a
# task file) with controller.launch overrides:=<file>, or as one more rosparam load.
# doc/controllers.md, Velocity loop: what each value does and what it was measured on.
reference_tracking:
  # 1/s per joint. A position gain wrapped around the loop is stable only below the loop's torque
  # filter (wam7w.conf: 180/180/56/56/10/30/3 rad/s), hence the low wrist gains; on the
  # simulator's position servo (kd/M about 10/s on J1 and J4) gains of 12 were unstable.
  position_gain: [6.0, 6.0, 6.0, 6.0, 4.0, 6.0, 1.0]
  integral_gain: [9.0, 9.0, 9.0, 9.0, 4.0, 9.0, 0.25]         # 1/s^2
  # rad: further than this from the measured joints the reference is dragged along (a push)
  max_error: [0.02, 0.02, 0.03, 0.03, 0.05, 0.05, 0.1]
  # rad/s: the most the integral adds. Holding a load L (N m) on a joint takes L / kp rad/s of
  # command (kp 42/42/18/18/3/3/3 N m s/rad), so the wrist holds at most ~1.2 N m this way.
  max_integral: [0.2, 0.2, 0.3, 0.3, 0.4, 0.4, 0.4]
  leak: 0.2                  # 1/s, q_ref relaxes toward the measured joints
  # Share of the command sent straight through; the rest reaches the arm through q_ref. Against
  # a stiff contact the loop turns a commanded velocity into force at once (its damping along
  # the shoulder's axes is of the order of 1000 N s/m), so the force servo's 0.004 m/s per N sent
  # in full is a loop gain of several: on the plant model of test_velocity_loop.cpp the press
  # bounced off a 30 kN/m plate (peaks of -13 to -26 N, contact lost) at 1.0, 0.5 and 0.25, and
  # held -5 +- 1 N at 0.1.
  feedforward: 0.1
