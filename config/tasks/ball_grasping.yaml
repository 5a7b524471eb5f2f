# Grasping tennis balls from an open drawer (Baum & Brock §IV-C). States in the order of the
# idealised linear plan; the reactive supervisor does not use that order, the linear baseline does.
task: ball_grasping
description: >
  Three views onto the open drawer funnel the camera by IBVS to a top-down view; from there the
  hand descends over the closest ball, pushes down, moves toward the front plate with the hand
  half inflated, and on reaching the plate (or pressing a ball against it) inflates fully and
  lifts out while pushing toward the plate.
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
states:
  - name: view_front
    ft: {mean: [0, 0, 0, 0, 0, 0]}
    vision_class: view_front
    controller: {name: ibvs_to_view_high, type: ibvs, target_view: view_high, hand_inflation: 0.0}
  - name: view_high
    ft: {mean: [0, 0, 0, 0, 0, 0]}
    vision_class: view_high
    controller: {name: ibvs_to_view_steep, type: ibvs, target_view: view_steep, hand_inflation: 0.0}
  - name: view_steep
    ft: {mean: [0, 0, 0, 0, 0, 0]}
    vision_class: view_steep
    controller: {name: ibvs_to_top_down, type: ibvs, target_view: top_down, hand_inflation: 0.0}
  - name: top_down
    ft: {mean: [0, 0, 0, 0, 0, 0]}
    vision_class: top_down        # top-down views, balls at various places and heights
    controller:
      name: descend_over_closest_ball
      type: ball_servo
      speed: 0.05                 # descent along tool z (down)
      stiffness: [300, 300, 300, 15, 15, 15]
      hand_inflation: 0.0
  - name: pushing_down
    ft: {mean: [0, 0, -5, 0, 0, 0]}
    vision_class: top_down
    controller:
      name: push_toward_front_plate
      type: impedance
      motion_direction: [1, 0, 0]
      speed: 0.03
      desired_wrench: [0, 0, -5, 0, 0, 0]
      servo_axes: [fz]
      stiffness: [300, 300, 300, 15, 15, 15]
      hand_inflation: 0.5
  - name: pushing_front_plate
    ft:
      mean: [-5, 0, 0, 0, 0, 0]
      covariance_diagonal: [2, 2, 150, 0.5, 0.5, 0.5]   # Fz hardly predictable here
    vision_class: top_down
    controller:
      name: grasp_and_lift
      type: impedance
      motion_direction: [0, 0, -1]
      speed: 0.04
      desired_wrench: [-5, 0, 0, 0, 0, 0]
      servo_axes: [fx]
      stiffness: [300, 300, 300, 15, 15, 15]
      hand_inflation: 1.0
