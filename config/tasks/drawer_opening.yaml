# Opening a drawer (Baum & Brock §IV-B). States in the order of the idealised linear plan;
# the reactive supervisor does not use that order, the linear baseline does.
task: drawer_opening
description: >
  The wrist camera sees the drawer; IBVS brings the hand to a pre-grasp view in front of the
  handle, an impedance controller moves forward until it touches the front plate, slides down
  while pushing with 5 N until the pre-curled fingers land on the handle, inflates and pulls.
frame_convention: >
  doc/interfaces.md. FT means are the load the tool applies to the sensor (ATI convention), i.e.
  the environment's force on the tool after tare and gravity compensation, in the tool frame
  wam/tool at its origin: z = approach (toward the drawer), x = palm side (down, toward the
  handle), y = z cross x. Pushing into the front plate reads Fz < 0; the hand pressing down on
  the handle reads Fx < 0; pulling against the fully opened drawer reads Fz > 0. Controller
  directions and desired wrenches use the same frame and sign: desired Fz = -5 means "push
  forward until the environment pushes back with 5 N".
transition:
  self_probability: 0.95        # A_ii = 0.95, A_ij = 0.05 / (K - 1), as in the paper
initial_state: free_space
ft:
  # free-space covariance I6(1/5, 1/5, 1/5, 1/20, 1/20, 1/20); used by every state below
  default_covariance_diagonal: [0.2, 0.2, 0.2, 0.05, 0.05, 0.05]
vision:
  model: config/vision/drawer_opening.pkl   # doc/vision_training_sim.md; null = FT only
  classes: [drawer_far, pregrasp_view, front_plate_view]
views_dir: config/views/drawer_opening
states:
  - name: free_space
    ft: {mean: [0, 0, 0, 0, 0, 0]}
    vision_class: drawer_far      # views of the drawer from about 1 m
    controller:
      name: ibvs_to_pregrasp
      type: ibvs
      target_view: pregrasp       # recorded view with the hand in front of the handle
      servo_gain: 1.0             # 1/s; the controller's default 0.5 took ~30 s in the simulator
      hand_inflation: 0.35        # pre-curl: finger tips point toward +x (down)
  - name: pregrasp
    ft: {mean: [0, 0, 0, 0, 0, 0]}
    vision_class: pregrasp_view   # small sphere around the pre-grasp view
    controller:
      name: approach_front_plate
      type: impedance
      motion_direction: [0, 0, 1]
      speed: 0.04
      stiffness: [300, 300, 300, 15, 15, 15]
      hand_inflation: 0.35
  - name: front_plate_contact
    ft: {mean: [0, 0, -5, 0, 0, 0]}
    vision_class: front_plate_view  # disk above the handle, touching the plate
    controller:
      name: slide_down_to_handle
      type: impedance
      motion_direction: [1, 0, 0]
      # Blocked by the handle, the admittance settles where speed x damping (100 N s/m) plus
      # the 1 N deadband balance the push: 0.06 m/s presses the handle with about 7 N.
      speed: 0.06
      desired_wrench: [0, 0, -5, 0, 0, 0]
      servo_axes: [fz]
      stiffness: [300, 300, 300, 15, 15, 15]
      hand_inflation: 0.35
  - name: handle_grasped
    # The paper's mean is Fx = -5, Fz = 0. Here Fz is spread (std 3 N about -2): the fingers land
    # on the bar while slide_down_to_handle still servoes Fz = -5, and pulling the rolling drawer
    # reads about +1. With Fz = 0 +- 0.45 the pressed-and-pushing wrench (Fx -5.5, Fz -7.5) stayed
    # front_plate_contact, and the slide pressed the bar without grasping: undisturbed seeds 3, 5,
    # 8 failed that now succeed (doc/design_notes.md, "Handle model").
    ft: {mean: [-5, 0, -2, 0, -0.1, 0], covariance_diagonal: [0.2, 0.2, 9.0, 0.05, 0.05, 0.05]}
    vision_class: front_plate_view
    controller:
      # The paper's text says "maintain Fz = -5 N" here, but its expected input is Fx = -5 N:
      # the hand presses down (+x) on the handle. We servo Fx, which is what the model expects.
      name: grasp_and_pull
      type: impedance
      motion_direction: [0, 0, -1]
      # Not used (motion_delay: 2.0 would press the bar 2 s before pulling, as the scripted pull
      # of test_sim_hand.py does): with it the reactive episodes of seeds 1 and 11 failed.
      speed: 0.03
      desired_wrench: [-5, 0, 0, 0, 0, 0]
      servo_axes: [fx]
      stiffness: [300, 300, 300, 15, 15, 15]
      hand_inflation: 1.0
  - name: drawer_open
    ft: {mean: [-5, 0, 5, 0, -0.1, 0]}
    vision_class: front_plate_view
    controller:
      name: release_and_retreat
      type: impedance
      motion_direction: [0, 0, -1]
      speed: 0.05
      stiffness: [300, 300, 300, 15, 15, 15]
      hand_inflation: 0.0
