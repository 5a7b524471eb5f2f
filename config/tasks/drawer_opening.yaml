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
# FT models fitted to recorded wrenches (each marked below with its samples), by
#   python -m online_behavior_selection.supervisor.ft_fit --task drawer_opening --covariance
#   diagonal --settle 0.1 --min-std-from-task --relabel front_plate_contact:f<=1=none --relabel
#   front_plate_contact:fx<=-4=handle_grasped --relabel
#   front_plate_contact:fz>=0.5=handle_grasped --lead handle_grasped=0.5 --persist
#   handle_grasped=front_plate_contact,drawer_open --skip-after push_ee=1.0 --pool
#   free_space,pregrasp --states free_space pregrasp front_plate_contact handle_grasped
#   none/seed_00001.bag none/seed_00002.bag none/seed_00003.bag light/seed_00001.bag
#   light/seed_00002.bag light/seed_00003.bag strong/seed_00001.bag strong/seed_00002.bag
#   strong/seed_00003.bag none/seed_00001.bag
#   (reactive drawer episodes recorded with `run_episode --bag`: seeds 1-3 of each condition
#   on the models before this fit, and undisturbed seed 1 on a first fit, whose slide stayed
#   on the bar for 52 s; doc/design_notes.md, "Fitted FT models")
states:
  - name: free_space
    # Fitted with pregrasp (one model: the sensor reads the same; vision tells them apart): the
    # measured tool load leaves Fx +0.16 N, Ty -0.06 N m; each std floored at the paper's
    # free-space noise (ft.default_covariance_diagonal), which the IBVS's shake (up to 1 N)
    # exceeds in Fy only.
    # fitted: 38396 samples; std 0.447 0.629 0.447 0.224 0.224 0.224
    ft: {mean: [0.16, 0, -0.03, 0, -0.06, 0], covariance_diagonal: [0.2, 0.3951, 0.2, 0.05, 0.05, 0.05]}
    vision_class: drawer_far      # views of the drawer from about 1 m
    controller:
      name: ibvs_to_pregrasp
      type: ibvs
      target_view: pregrasp       # recorded view with the hand in front of the handle
      servo_gain: 1.0             # 1/s; the controller's default 0.5 took ~30 s in the simulator
      hand_inflation: 0.35        # pre-curl: finger tips point toward +x (down)
  - name: pregrasp
    # fitted: 38396 samples; std 0.447 0.629 0.447 0.224 0.224 0.224
    ft: {mean: [0.16, 0, -0.03, 0, -0.06, 0], covariance_diagonal: [0.2, 0.3951, 0.2, 0.05, 0.05, 0.05]}
    vision_class: pregrasp_view   # small sphere around the pre-grasp view
    controller:
      name: approach_front_plate
      type: impedance
      motion_direction: [0, 0, 1]
      speed: 0.04
      stiffness: [300, 300, 300, 15, 15, 15]
      hand_inflation: 0.35
  - name: front_plate_contact
    # Fitted to the hand pushing the plate (approach, slide): the slide's Fz servo of -5 N reads
    # about -2 N while it moves. Touches below 1 N (what the sensor cannot tell from free space)
    # are left out; so are the pulls (Fz > 0) and the blocked slide (Fx < -4), the bar's.
    # Paper: Fz = -5.
    # fitted: 11799 samples; std 0.934 0.447 0.841 0.224 0.224 0.224
    ft: {mean: [-0.45, 0.07, -2.04, 0.01, 0.03, 0], covariance_diagonal: [0.8729, 0.2, 0.7067, 0.05, 0.05, 0.05]}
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
    # Fitted to the fingers on the bar: pressed by the blocked slide (Fx -7, Fz -5: the slide's
    # speed x damping + deadband, and its Fz servo) and pulling (Fx -5 servoed, up to -30 when
    # the arm presses harder as the drawer opens; Fz +1...+3). The truth names this state only
    # once the hand has inflated, so the fit's label rules (above `states:`) count the pressed
    # bar, the inflation and the truth's chatter while pulling as this state's
    # (doc/design_notes.md, "Fitted FT models"). Paper: Fx = -5, Fz = 0.
    # fitted: 80335 samples; std 7.692 1.102 3.698 0.224 0.224 0.245
    ft: {mean: [-7.59, 0.08, -0.12, -0.03, -0.01, 0.2], covariance_diagonal: [59.1686, 1.2154, 13.6779, 0.05, 0.05, 0.0599]}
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
    # Not fitted: an episode ends 1 s after the drawer is 0.27 m open, so the bags hold at most
    # 0.15 s at the stop (40 samples in 2 of 10 bags). The paper's pull against the stop; the
    # truth's drawer_open (opening >= 0.20 m) is the pull, this state's only at the stop.
    ft: {mean: [-5, 0, 5, 0, -0.1, 0]}
    vision_class: front_plate_view
    controller:
      name: release_and_retreat
      type: impedance
      motion_direction: [0, 0, -1]
      speed: 0.05
      stiffness: [300, 300, 300, 15, 15, 15]
      hand_inflation: 0.0
