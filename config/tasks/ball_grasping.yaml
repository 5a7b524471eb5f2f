# Grasping tennis balls from an open drawer (Baum & Brock §IV-C). States in the order of the
# idealised linear plan; the reactive supervisor does not use that order, the linear baseline does.
task: ball_grasping
description: >
  Three views onto the open drawer funnel the camera by IBVS to a top-down view; from there the
  hand descends over the closest ball, pushes down, moves toward the front plate with the hand
  half inflated, and on reaching the plate (or pressing a ball against it) inflates fully and
  lifts out while pushing toward the plate.
  Deviations from the paper, for the simulated soft hand (the pick-up recipe in
  doc/simulation.md, test/unit/simulation/test_sim_ball_pickup.py): the hand goes down with the
  fingers pre-curled (inflation 0.21, tips ahead of and below the tool origin) with the tool
  origin 0.13 m behind the ball, not centred on it, so the curling fingertips get under the
  ball; it comes down to 0.2 m above the ball before centring over it (in reach pointing down);
  it slides toward the plate pressing 3 N down (recipe 2 N) by a force servo toward 12 N on
  the plate (beyond the plate model's 5.4 N, so that the model is reached in finite time), and it
  lifts at inflation 0.7 (fully inflated fingers curl past the ball) pushing 8 N toward the
  plate (5 N lets the hand back off as the fingers close); the plate-contact model is at
  Fx = -5.4 N, Fz +0.4 N (fitted), the floor's at Fz -4.4 N: the push down tells them apart.
frame_convention: >
  doc/interfaces.md. FT means are the environment's force on the tool (ATI convention) after tare
  and gravity compensation, in the tool frame wam/tool at its origin: z = approach (down into the
  drawer in the top-down states), x = palm side (toward the drawer's front plate), y = z cross x.
  Pushing down on the bottom reads Fz < 0; pushing toward the front plate reads Fx < 0.
transition:
  self_probability: 0.95
initial_state: view_front
ft:
  # free-space covariance I6(2, 2, 2, 1/2, 1/2, 1/2): contact here is less predictable
  default_covariance_diagonal: [2, 2, 2, 0.5, 0.5, 0.5]
vision:
  model: config/vision/ball_grasping.pkl    # doc/vision_training_sim.md; null = FT only
  classes: [view_front, view_high, view_steep, top_down]
views_dir: config/views/ball_grasping
# FT models fitted to recorded wrenches (each marked below with its samples), by
#   python -m online_behavior_selection.supervisor.ft_fit --task ball_grasping --covariance
#   diagonal --settle 0.1 --min-std-from-task --persist pushing_front_plate=pushing_down
#   --skip-after push_ee=1.0 --pool view_front,view_high,view_steep,top_down none/seed_00002.bag
#   light/seed_00001.bag
states:
  - name: view_front
    # The four views: one model fitted to all of them (no contact; vision tells them apart).
    # fitted: 29700 samples; std 1.414 1.414 1.414 0.707 0.707 0.707
    ft: {mean: [0.04, 0, -0.01, 0, -0.04, 0], covariance_diagonal: [2, 2, 2, 0.5, 0.5, 0.5]}
    vision_class: view_front
    controller: {name: ibvs_to_view_high, type: ibvs, target_view: view_high, hand_inflation: 0.0}
  - name: view_high
    # fitted: 29700 samples; std 1.414 1.414 1.414 0.707 0.707 0.707
    ft: {mean: [0.04, 0, -0.01, 0, -0.04, 0], covariance_diagonal: [2, 2, 2, 0.5, 0.5, 0.5]}
    vision_class: view_high
    controller: {name: ibvs_to_view_steep, type: ibvs, target_view: view_steep, hand_inflation: 0.0}
  - name: view_steep
    # fitted: 29700 samples; std 1.414 1.414 1.414 0.707 0.707 0.707
    ft: {mean: [0.04, 0, -0.01, 0, -0.04, 0], covariance_diagonal: [2, 2, 2, 0.5, 0.5, 0.5]}
    vision_class: view_steep
    controller: {name: ibvs_to_top_down, type: ibvs, target_view: top_down, hand_inflation: 0.0}
  - name: top_down
    # fitted: 29700 samples; std 1.414 1.414 1.414 0.707 0.707 0.707
    ft: {mean: [0.04, 0, -0.01, 0, -0.04, 0], covariance_diagonal: [2, 2, 2, 0.5, 0.5, 0.5]}
    vision_class: top_down        # top-down views, balls at various places and heights
    controller:
      name: descend_behind_closest_ball
      type: ball_servo
      speed: 0.05                 # descent along tool z (down)
      # tool origin 0.13 m behind the ball along -tool x (palm side toward ball and plate)
      target_offset: [-0.13, 0, 0]
      stiffness: [300, 300, 300, 15, 15, 15]
      hand_inflation: 0.21        # pre-curled: fingertips 63 mm ahead, 87 mm below the tool
  - name: pushing_down
    # Fitted to sliding on the floor: fingertip friction and the ball pushed ahead (Fx), the 3 N
    # servo pressing down (with the measured tool load it reads Fz -4.4). Paper (0, 0, -5). Each
    # std floored at the task's free-space noise (ft.default_covariance_diagonal), as every
    # state here: the fitted spreads are below it, except the plate's Fz.
    # fitted: 11186 samples; std 1.414 1.414 1.414 0.707 0.707 0.707
    ft: {mean: [-3.25, 0.05, -4.41, 0, -0.13, 0], covariance_diagonal: [2, 2, 2, 0.5, 0.5, 0.5]}
    vision_class: top_down
    controller:
      name: push_toward_front_plate
      type: impedance
      # The slide is a force servo on Fx (0.004 m/s/N: 4.8 cm/s in free space, 3 cm/s against
      # the floor's 4 N of friction, like the recipe). A speed along tool x instead stops where
      # speed x damping + deadband balance (4 N at 3 cm/s): short of the plate model, so the MAP
      # never reached it. Its target is beyond the plate model's Fx (then -8 N): servoing to
      # the model's Fx itself approaches it ever slower (the soft fingers are a soft contact), and the MAP
      # took 5 s to follow the hand onto the plate (ball seed 2). The lift takes
      # over once the MAP reads the plate.
      motion_direction: [1, 0, 0]
      speed: 0.0
      desired_wrench: [-12, 0, -3, 0, 0, 0]   # paper -5; see description
      servo_axes: [fx, fz]
      stiffness: [300, 300, 300, 15, 15, 15]
      # center_on_ball (tool y follows the detected ball during the slide) stays off: on with
      # the rest of a80d342 it took 12 of 18 balls over grasping seeds 1-2 of the three
      # conditions against 17 of 18 at 8182232, and the linear baseline none in seed 2, though
      # it helped light seeds 6 and 7 (doc/design_notes.md, Ball grasping).
      center_on_ball: false
      # Once the ball presses on the plate (-Fx >= 6 N), its torque about tool z says how far off
      # the hand's axis it is, and the hand slides sideways onto it: the grasp at the plate
      # tolerates about 1 cm without this and about 2 cm with it (tools/ball_pickup_reach.py
      # --center-on-contact).
      center_on_contact: true
      hand_inflation: 0.21        # paper: half inflated; the pre-curl of the descent
  - name: pushing_front_plate
    # Fitted to the hand on the plate or on a ball against it, and lifting the ball out (the
    # truth calls the lift pushing_down: the hand touches a ball; the fit counts it here). Paper
    # Fx = -5. Before: Fx -8, Fz std 12 (hand-set).
    # fitted: 17144 samples; std 1.414 1.414 3.307 0.707 0.707 0.707
    ft: {mean: [-5.36, -0.12, 0.38, 0, -0.31, 0.02], covariance_diagonal: [2, 2, 10.938, 0.5, 0.5, 0.5]}
    vision_class: top_down
    controller:
      name: grasp_and_lift
      type: impedance
      motion_direction: [0, 0, -1]
      # The recipe rises at 3 cm/s. The admittance yields (F - 1 N deadband) / 100 N s/m to the
      # load along the lift: the pinched ball drags the hand down with Fz +3.5 N (ball seed 1
      # bag), and at 3 cm/s it rose at 5 mm/s. 5.5 cm/s leaves the recipe's 3 cm/s.
      speed: 0.055
      motion_delay: 1.5           # recipe: squeeze, then rise once the fingers have closed
      center_on_contact: true     # during the squeeze (the delay), as on the slide
      desired_wrench: [-8, 0, 0, 0, 0, 0]   # paper -5; see description
      servo_axes: [fx]
      stiffness: [300, 300, 300, 15, 15, 15]
      hand_inflation: 0.7         # paper: fully inflated; 1.0 curls the fingers past the ball
