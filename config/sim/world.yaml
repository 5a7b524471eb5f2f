# World parameters of the MuJoCo simulation (loaded by simulation/world_params.py; every key is
# required and checked). Units: metres, kilograms, seconds, radians, newtons.
physics:
  timestep: 0.002          # = the 500 Hz driver period (libbarrett 2 ms)
  noslip_iterations: 3     # DESIGN.md §6: balls creep out of the hand without it
  solver_iterations: 50
  contact_solref: [0.005, 1.0]
  contact_solimp: [0.9, 0.95, 0.001]
robot:
  # wam/base_link (DH frame 0, at the shoulder) in the world; the robot faces +x (the cabinet).
  base_xyz: [0.0, 0.0, 0.60]
  base_yaw: 0.0
  # Reflected motor inertia per joint (the WAM's cable drives make it dominate the wrist).
  armature: [0.20, 0.20, 0.08, 0.08, 0.01, 0.01, 0.004]
  # Joint PD of the driver's position/velocity tracking (libbarrett-like magnitudes, N·m/rad
  # and N·m·s/rad); gravity is compensated with the calibrated arm+hand model. Velocity
  # reversals every 0.1 s overshoot 1.8x on J1 with this kd (1.2x at 4x; the sim has no joint
  # friction): tools/sim_tracking_probe.py. 4x was tried and left out: with it (and the measured
  # tool load) the reactive drawer episodes of seeds 1 and 11 failed.
  kp: [900.0, 2500.0, 600.0, 500.0, 50.0, 50.0, 8.0]
  kd: [10.0, 20.0, 5.0, 2.0, 0.5, 0.5, 0.05]
  home: [0.0, -2.0, 0.0, 3.13, 0.0, 0.0, 0.0]
  # Nominal start pose of the drawer task: wrist camera sees the cabinet front from ~0.55 m,
  # tool z toward the cabinet, tool x down. Each joint is jittered uniformly by ±start_jitter.
  start_drawer: [0.0, 0.11, 0.0, 2.48, 0.0, -0.73, 0.0]
  # Nominal start pose of the ball task: camera looks down at the open drawer from the front
  # (the same camera-to-drawer pose as before the cabinet moved 0.13 m closer, so the views and
  # vision models still apply: rendered start views differ by 3/255 on average, the floor).
  start_balls: [0.0, -0.3049, 0.0, 2.6204, 0.0, 0.0645, 0.0]
  start_jitter: 0.04
  joint_move_speed: 0.5    # rad/s of /wam/joint_move and /wam/go_home (largest joint)
  velocity_limit: 1.5      # rad/s, commands are clamped to it (counted)
  # What a /wam/jnt_vel_cmd stream drives (doc/simulation.md, Arm servo). position: the
  # commanded velocity integrated into a position reference that kp/kd above track (every
  # committed run so far). velocity_loop: the real driver's, wam_node -> Wam::trackReferenceSignal
  # -> jvController1 (a PD on the low-passed joint velocity) -> jvController2 (a first-order
  # low-pass on its torque), plus gravity compensation; it has no position term, so a pushed arm
  # gives way and stays where it was pushed. Holding and joint moves use kp/kd in both.
  stream_servo: position
  velocity_loop:           # libbarrett config/wam7w.conf, joint_velocity_control/_filter
    kp: [42.0, 42.0, 18.0, 18.0, 3.0, 3.0, 3.0]        # N·m·s/rad (ki is 0 there)
    kd: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.1]            # N·m·s²/rad
    torque_limit: [25.0, 20.0, 15.0, 15.0, 5.0, 5.0, 5.0]       # N·m, control_signal_limit
    torque_filter_omega: [180.0, 180.0, 56.0, 56.0, 10.0, 30.0, 3.0]  # rad/s, jvController2
    velocity_filter_omega: 180.0                        # rad/s, joint_velocity_filter
hand:
  finger_count: 4
  finger_spacing: 0.0225
  link_count: 3
  link_length: 0.037
  link_radius: 0.009
  link_mass: 0.015
  curl_at_full_inflation: 1.4835   # 85 degrees per joint
  kp: 0.6
  kv: 0.01
  torque_limit: 0.5
  # 1/s: the valves fill/empty the fingers at most this fast (full in 3.3 s). Faster (0.8)
  # squirts a ball pinched against the slippery plate up out of the fingers (3 of 10 pick-ups).
  inflation_rate: 0.3
  friction: 1.0
ft_sensor:
  force_noise_std: 0.05    # N, white
  torque_noise_std: 0.003  # N·m, white
  bias_drift_std: 0.0      # N/sqrt(s) random walk of the force bias (0: none)
  saturation: 99.99        # N, like wam_node's FT
cabinet:
  # Cabinet front face centre at its foot, in the world, per task; its outward normal faces the
  # robot. The WAM reaches a horizontal pull of 0.3 m only with the handle at or above shoulder
  # height, and the open drawer top-down only below it, so the drawer task stands the cabinet
  # on a 0.30 m plinth (handle 0.10 m above the shoulder) and the ball task does not. In the
  # ball task the hand's fingertips go down 0.11-0.13 m behind a ball (the pick-up in
  # doc/simulation.md) and the tool pointing down reaches x <= 0.85 m at the drawer floor, so
  # the cabinet stands 0.82 m out (open plate at 0.57 m, balls at 0.59-0.67 m). The drawer
  # cabinet stands at 0.99, not 1.03: at 1.03 an IBVS that stopped 20-25 deg off in yaw left
  # the approach with the elbow straight short of the plate (undisturbed seeds 7, 9).
  front_xyz_drawer: [0.99, 0.0, 0.30]
  front_xyz_balls: [0.82, 0.0, 0.0]
  yaw: 0.0                 # extra rotation about z (0: front faces -x, toward the robot)
  jitter_xy: 0.02          # uniform ± by seed
  jitter_yaw: 0.05
  depth: 0.50
  width: 0.56
  height: 0.50
drawer:
  mass: 2.0
  # A drawer on rollers: pulling it open must read well below the 5 N of the paper's 'drawer
  # fully opened' model (its 'handle grasped' model expects Fz = 0 while pulling).
  slide_friction: 1.5      # N, frictionloss of the prismatic joint
  slide_damping: 2.0       # N·s/m
  # Front plate friction (lacquered wood; wins over the hand's and balls' 1.0 by geom priority).
  # A ball pinched between the curling fingertips and the plate must slide up it: at 1.0 it
  # jams (pick-up 1 of 10); slippery for the ball alone, the fingertips catch (5 of 10).
  plate_friction: 0.3
  travel: 0.30             # m, joint limit
  handle_radius: 0.010
  handle_length: 0.150
  handle_proud: 0.035      # plate face to bar axis
  start_opening_balls: 0.25  # ball task starts with the drawer open this far
balls:
  count: 3
  radius: 0.0335
  mass: 0.10
  friction: 1.0
  # m, rolling friction (MuJoCo: resisting torque = this x normal force; 0 = none, contact
  # dimension 4). Without it a ball nudged by the hand rolled on at a steady 1-2 cm/s until a
  # wall stopped it (ball seed 3: two balls 0.3 m into the cabinet, out of
  # view and reach). 0.001 is a rolling resistance coefficient of 0.03 (0.001 / radius), an
  # assumption for a felt ball on wood, not a measurement: a 0.1 m/s nudge now stops within
  # 0.09 m (0.3 m, at the drawer's wall, without).
  rolling_friction: 0.001
  rgba: [0.80, 1.0, 0.10, 1.0]   # fluorescent yellow-green, absent from every texture
  # Balls start with their centre within this of the front plate's inner face. The pick-up (tool
  # 0.13 m behind the ball, slide to the plate) lifts a ball lying 0.04-0.08 m from the plate
  # 39 of 40 times, at 0.09 m 7/10, at 0.10 m 0/10 (the back of the hand lands on the cabinet
  # face): tools/ball_pickup_reach.py. 0.11 left seed 1's three balls out of reach.
  max_distance_from_plate: 0.08
  # The drawer task's balls (in the closed drawer: they roll and load it as it opens) keep the
  # wider layout, the one the drawer task's committed results were measured on.
  drawer_task_max_distance_from_plate: 0.11
  # The experimenter takes a ball the hand has lifted out of the drawer's box once it has been
  # out this long, and puts it aside out of view (behind the robot), so that the hand is empty
  # for the next ball: the paper counts balls removed of three, and its four states have no
  # place-the-ball step. A ball that falls back in before then is not taken. false: never.
  experimenter_takes_removed: true
  experimenter_take_delay: 1.0   # s
camera:
  width: 640
  height: 480
  focal_px: 615.0          # D435 colour at 640x480; fx = fy, principal point at the centre
  rate_hz: 30.0
  depth_min: 0.10          # m; nearer or farther pixels read 0 (no depth), like the D435
  depth_max: 6.0
  latency: 0.033           # s of sim time from exposure to publication (fixed: deterministic)
