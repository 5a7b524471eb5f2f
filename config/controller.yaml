# Controller nodelet parameters (private, ~name). Every value here is the built-in default;
# doc/controllers.md explains each. Units: SI (m, rad, s, N).
rate: 500.0                  # Hz, command stream to the driver (libbarrett period 2 ms)
state_rate: 50.0             # Hz, ~state (ControllerState) and the hand inflation refresh
lockstep: false              # true (sim time): one tick per joint state + /lockstep/ack
backend: wam_driver          # wam_driver (jnt_vel_cmd, wam_msgs/RTJointVel) | ros_control
                             # (velocity_controller/command, std_msgs/Float64MultiArray)
views_dir: ""                # IBVS goal views: <views_dir>/<view_id>/{color,depth}.png, view.yml
robot_description_param: robot_description   # URDF parameter (resolved in the node namespace)
base_frame: wam/base_link
tool_frame: wam/tool
camera_frame: camera_color_optical_frame
wrench_frame: wam/tool       # /supervisor/wrench must be in this frame, else it is rejected
image_pair_tolerance: 0.02   # s, colour and depth images pair when their stamps differ less
diagnostics_period: 1.0      # wall s between /diagnostics reports (0 = none)

# Inputs older than these hold the arm (zero velocity) until fresh data returns.
joint_state_timeout: 0.05
wrench_timeout: 0.1          # only for IMPEDANCE and BALL_SERVO
image_timeout: 0.5           # only for IBVS
command_timeout: 2.0         # 0 = a command never expires

# Always enforced, whatever controller runs; saturation is reported in ~state.
max_joint_velocity: 0.5      # rad/s (the URDF allows 1.5; the lower one applies)
max_linear_speed: 0.15       # m/s at the tool origin
max_angular_speed: 0.5       # rad/s
joint_limit_margin: 0.05     # rad kept free before every URDF joint limit
joint_limit_recovery_gain: 6.0  # 1/s: a joint a load pushed inside the margin moves back out
                             # at this times its depth (0 = off); at 2 the pull still took
                             # wam_j6 to 0.019 rad from its limit (doc/controllers.md)
dls_damping: 0.02            # damped least squares lambda
# Singularity-adaptive damping: where the smallest singular value of the Jacobian is below
# dls_singular_region, lambda^2 grows by (1 - (sigma_min/region)^2) * dls_damping_max^2 (0 = off).
# Near J2 = 0 (J1 and J3 nearly aligned: the ball task's start, sigma_min 0.03-0.1) the constant
# lambda let J1 and J3 spin against each other up to their limits (doc/controllers.md).
dls_singular_region: 0.08
dls_damping_max: 0.1
# Null-space joint-limit avoidance: a joint within the band (rad) of a URDF limit is moved away
# at gain x its depth in the band (1/s), projected so the tool twist is kept (0 = off): a joint
# clamped at its limit loses its share of every twist (doc/controllers.md).
limit_avoidance_band: 0.4
limit_avoidance_gain: 1.0
# true: a joint over its velocity cap or the margin ramp is fixed there and the twist is solved
# again with the other joints, instead of one uniform scale for all joints (doc/controllers.md;
# off for both tasks since the adaptive damping)
resolve_clamped_joints: false
max_contact_force: 60.0      # N, above it: stop pushing, back off (0 = off; on: every controller
                             # needs a fresh wrench, so a silent FT sensor holds the arm)
force_backoff_speed: 0.02    # m/s, back-off speed along the contact force
# Workspace box for the tool origin (wam/base_link, m): config/safety.yaml's box 0.03 m in on
# every side. Within workspace_band of a face the speed toward it ramps to zero at the face;
# outside, the tool moves back in at workspace_recovery_gain x its distance out (1/s).
workspace:
  min: [-0.17, -0.97, -0.32]
  max: [1.27, 0.97, 1.37]
workspace_band: 0.05
workspace_recovery_gain: 2.0
max_joint_acceleration: 0.0  # rad/s^2, largest change of a joint's command per second; 0 = off
                             # (4.0 lost pushed drawer episodes: doc/controllers.md); a HOLD
                             # always stops at once

# The joint reference the core keeps for drivers that only track joint velocities (libbarrett's
# joint-velocity loop behind wam_node, a ros_control velocity interface: nothing there holds a
# position). It integrates the commanded joint velocities into q_ref and sends
#   feedforward x command + position_gain (q_ref - q) + integral,
#   integral' = integral_gain (q_ref - q)
# so a load is held without an error and a force servo's motion into a surface builds the
# pressing force here. q_ref stays within max_error of the measured joints (a push drags it along)
# and leaks toward them at leak (1/s). Per joint, chain order. doc/controllers.md, Velocity loop.
# OFF here (position_gain empty): on a driver that integrates the stream into a position
# reference itself (the simulator's robot.stream_servo position) a second integrator around it
# failed the drawer task. config/velocity_loop_controller.yaml turns it on: load it for a WAM
# on wam_node and for the simulator's velocity_loop servo.
reference_tracking:
  position_gain: []          # 1/s; off. On: [6.0, 6.0, 6.0, 6.0, 4.0, 6.0, 1.0]
  integral_gain: [9.0, 9.0, 9.0, 9.0, 4.0, 9.0, 0.25]         # 1/s^2
  max_error: [0.02, 0.02, 0.03, 0.03, 0.05, 0.05, 0.1]        # rad
  max_integral: [0.2, 0.2, 0.3, 0.3, 0.4, 0.4, 0.4]           # rad/s
  leak: 0.2                  # 1/s
  feedforward: 0.1           # share of the command sent straight through (below)

impedance:
  default_stiffness: [300.0, 300.0, 300.0, 10.0, 10.0, 10.0]  # used where the command says 0
  linear_damping: 100.0      # N s/m: held axes move at (K e + F) / D
  angular_damping: 5.0       # N m s/rad
  force_gain: 0.004          # m/s per N of force error on force-servoed axes
  torque_gain: 0.05          # rad/s per N m of torque error
  force_deadband: 1.0        # N ignored by the compliance of held axes (sensor noise)
  torque_deadband: 0.1       # N m
  # center_on_ball commands (the ball task's slide): the ball followed is the detection ahead of
  # the tool origin along tool x, at most center_reach (m), and within center_window (m) along
  # tool y of where the hand is held
  center_reach: 0.30
  center_window: 0.05
  # center_on_contact commands (the ball task at the front plate): while -Fx >= min_force (N) and
  # before the command's motion, tool y moves at gain (m/s per N m) times Tz past deadband (N m),
  # at most max_speed (m/s). tools/ball_pickup_reach.py --center-on-contact measured them.
  # The rest place leads the tool sideways by at most max_lead (m): against the drawer's side
  # wall the hand presses with at most stiffness x max_lead (6 N), not a spring wound up while
  # the torque lasts (13-18 N, whose friction held the lift: ball seed 5). 0.02 m is
  # the lag of the free hand centring at max_speed (max_speed x damping / stiffness, 1.7 cm).
  contact_center_gain: 0.5
  contact_center_min_force: 6.0
  contact_center_deadband: 0.01
  contact_center_max_speed: 0.05
  contact_center_max_lead: 0.02

ball_servo:
  xy_gain: 1.0               # 1/s, horizontal servo of the tool over the ball
  orientation_gain: 1.0      # 1/s, tool z toward world -z
  max_xy_speed: 0.08         # m/s
  force_guard: 8.0           # N, |F| above it stops the descent
  detection_timeout: 0.5     # s, older detections are ignored
  descend_within: 0.03       # m, the tool descends only once over its target
  approach_height: 0.2       # m, tool origin above the ball while off target (fingertips clear the rim; in reach)
  approach_band: 0.05        # m, below approach_height - this and off target: rise before moving sideways
  # m, tool origin above the last ball seen while no ball is remembered (lost or given up): the
  # camera sees more of the drawer floor than from approach_height (ball seed 2: at
  # 0.19 m above a ball behind the hand it saw none, and held for the last 34 s)
  search_height: 0.32
  # m, before any ball has been seen: horizontal travel along where the camera looked (no
  # descent). The MAP can reach top_down with the camera still short of the drawer (ball seed 1:
  # the balls behind the front plate, 0.25 m ahead; it held for 115 s). 0: hold.
  search_forward: 0.25
  # m, with no ball in view, none targeted and none remembered to look at (lifted out, given up,
  # rolled away), sweep at search_height along the front plate (perpendicular to the held
  # heading): over the last ball's place +-search_step, +-2 search_step, ... up to
  # +-search_sweep, looked_for at each, then again. Without it the hand holds over the last
  # ball's place with none in view: 60-90 s of undisturbed ball seeds 2 and 3. 0: hold.
  search_sweep: 0.24
  search_step: 0.12          # m; the camera's footprint from search_height is ~0.35 m wide
  # With a target offset (the ball task's tool 0.13 m behind the ball) take the ball foremost
  # along the slide (-offset: toward the front plate), not the one closest to where the tool
  # aims: the hand then slides it to the plate with no other ball in its way and, the balls
  # being nearest the plate, not by the cabinet face. Scripted pick-up (seeds 1-10):
  # the ball nearest the plate 9/10, the one farthest from it 4/10 (2 out of reach).
  # false: the paper's closest ball.
  foremost_along_offset: true
  # Hold tool x (the palm side: the slide and the lift act along it) at the horizontal heading
  # it had when the servo first ran after an IBVS controller (which faces it to the drawer);
  # false: only tool z is servoed down and the yaw is free (it drifted 90-180 degrees, ball
  # seeds 1 and 3).
  hold_heading: true
  target_memory: 5.0         # s, a ball that left the view is still servoed on (base frame)
  # s, every ball seen while servoing is remembered (base frame) this long. With no ball in view
  # and none targeted (lifted out, lost, given up) the servo goes to look from search_height over
  # the nearest remembered one, and forgets it after looked_for s there with nothing in view
  # (ball seed 2: after the first ball, two balls 0.09 and 0.28 m aside stayed out of
  # view for 66 s). 0: off.
  seen_memory: 60.0
  looked_for: 1.0
  # rad: balls are remembered only with the camera this near looking straight down. During the
  # oblique approach the MAP can flicker to top_down; balls remembered from there sent the hand
  # where the approach had to undo it (ball seed 2: first ball out 31 s later).
  seen_max_tilt: 0.5
  same_ball: 0.04            # m, detections farther from the remembered ball are other balls
  blocked_after: 2.0         # s guarded (|F| > force_guard) over the target: approach blocked, next ball
  blocked_memory: 30.0       # s a blocked ball is skipped
  ball_radius: 0.0335        # m, depth from apparent size when a detection has no 3-D position

ibvs:
  default_gain: 0.5          # lambda (1/s) when ControllerCommand.servo_gain is 0
  ratio_test: 0.6            # SIFT ratio test (the paper)
  # which matches enter the feature memory: pnp (one rigid camera motion from the goal view
  # explains them: PnP RANSAC on the goal view's 3-D points) or fundamental (the epipolar test,
  # which the drawer task keeps: config/tasks/drawer_opening_controller.yaml)
  outlier_check: pnp
  inlier_reprojection_px: 8.0  # pnp: a match reprojected farther than this is an outlier
  image_scale: 0.5           # SIFT on the half-size image: ~4x faster, keeps up with 30 fps
  sift_features: 1000        # keypoints per image (0 = all)
  max_features: 16           # point features in the servo law (tick time grows with it)
  min_features: 4            # fewer usable features -> hold
  memory_max_age: 60.0       # s, remembered 3-D feature positions older than this are dropped
  min_depth: 0.05            # m
  law_timeout: 0.02          # s, timer mode: a servo-law result (own thread) older than this holds
  twist_time_constant: 0.15  # s, low-pass on the IBVS twist (each frame steps the law; 0 = off)
  law_damping: 0.1           # mu of the law's damped inverse (L^T L + mu^2 I)^-1 L^T (0 = pinv)
  # rad/s^2, ramp on the joint commands while an IBVS runs (0 = only max_joint_acceleration
  # above); contact controllers switched to from it are not ramped by it
  max_joint_acceleration: 0.0
