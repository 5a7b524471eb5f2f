# Training views (per task, per vision class) and IBVS goal views rendered in the simulator by
# tools/record_sim_views.py (see doc/vision_training_sim.md). Read by
# simulation/view_capture.py: load_view_sets; every key is checked, unknown keys are refused.
#
# Poses are in the *drawer front frame*: origin at the centre of the drawer front plate's outer
# face at the cabinet's floor level, x = outward normal (toward the robot), z up (the handle bar
# axis is at (0.035, 0, 0.40), the drawer floor at z 0.34, plate top 0.477, slot top 0.48).
# eye/target/up give the centre view of the camera optical frame (z toward target, image top
# toward up). In the drawer task (tool z toward the cabinet, tool x down) the camera sits
# 0.08 m behind, 0.085 m to the side and 0.06 m below the tool origin:
# camera eye = tool + (0.08, 0.085, -0.06) (urdf: CAMERA_XYZ in tools/generate_urdf.py).
# Sizes in metres, angles in degrees. seed / held_out_seed draw the training and the held-out
# poses; world seeds (cabinet pose jitter, ball places) follow from them, views_per_world
# consecutive samples share one world.
tasks:
  drawer_opening:
    views_per_world: 4
    goal_views:
      pregrasp: pregrasp_view
    classes:
      # free space: the drawer from about 1 m, various directions, down to 0.30 m (the IBVS
      # approach to the pre-grasp view passes there; without them those views read as
      # front-plate views)
      drawer_far:
        kind: range
        eye: [0.7, 0.085, 0.515]
        target: [0, 0.085, 0.415]
        distance: [0.30, 0.95]
        azimuth_deg: 25
        elevation_deg: 12
        target_jitter: 0.08
        angle_deg: 4
        hand_inflation: [0.0, 0.35]   # deflated at the start, pre-curled by the IBVS
        count: 150
        seed: 11
        held_out_count: 40
        held_out_seed: 111
      # pre-grasp: the hand just in front of the handle (tool at x 0.12, 0.12 above the bar),
      # tool z toward the cabinet, tool x down; a small sphere around it
      # pre-grasp: around the pre-grasp view and along the approach corridor up to the plate
      # (camera 0.145 m = finger tips touching). Near the plate this overlaps front_plate_view on
      # purpose: there the two look alike (the paper, §IV-B) and the FT contact force decides.
      pregrasp_view:
        kind: range
        eye: [0.2, 0.085, 0.46]
        target: [0, 0.085, 0.46]
        distance: [0.145, 0.225]
        azimuth_deg: 8
        elevation_deg: 8
        target_jitter: 0.02
        angle_deg: 3
        hand_inflation: 0.35
        count: 120
        seed: 12
        held_out_count: 40
        held_out_seed: 112
      # free space too: near the pre-grasp view but 15-40 deg off its axis. An IBVS still
      # turning toward the goal passes there, and without these views they read as pre-grasp
      # views (undisturbed seeds 3, 7, 9 began the approach 20-30 deg off in yaw
      # and met the plate askew, or not at all); the approach then starts only once aligned.
      drawer_near_off_axis:
        class: drawer_far
        kind: range
        eye: [0.2, 0.085, 0.46]
        target: [0, 0.085, 0.46]
        distance: [0.16, 0.30]
        azimuth_deg: 40
        elevation_deg: 28
        min_off_axis_deg: 20
        target_jitter: 0.01
        angle_deg: 3
        hand_inflation: 0.35
        count: 100
        seed: 14
        held_out_count: 40
        held_out_seed: 114
      # front-plate contact (and handle grasped, drawer open): the pre-curled finger tips on
      # the plate (tool at x 0.065), anywhere on a disk above the handle
      front_plate_view:
        kind: disk
        eye: [0.145, 0.085, 0.475]
        target: [0, 0.085, 0.475]
        disk_axes: [y, z]
        radius: 0.06
        angle_deg: 2
        hand_inflation: [0.35, 1.0]   # pre-curl .. grasping (deflated straight fingers would
                                      # stand 4 cm into the plate at this distance)
        count: 120
        seed: 13
        held_out_count: 40
        held_out_seed: 113
  ball_grasping:
    views_per_world: 4
    goal_views:
      view_high: view_high
      view_steep: view_steep
      top_down: top_down
    classes:
      # Approach angles below horizontal (the ground-truth phases of simulation/ground_truth.py
      # split at 25, 50 and 70 deg): front ~18, high (the start) ~46, steep ~60, top-down ~74..90. A
      # straight-down camera reaches only base x <= 0.70 (the drawer floor starts at ~0.73), so
      # the top-down views stand over the front plate and lean up to ~16 deg into the drawer.
      view_front:
        kind: sphere
        eye: [0.35, 0.0, 0.78]
        target: [-0.15, 0.0, 0.618]
        radius: 0.03
        angle_deg: 3
        hand_inflation: 0.0
        count: 100
        seed: 21
        held_out_count: 40
        held_out_seed: 121
      # view_high is the start view: around the camera of the nominal start pose
      # (config/sim/world.yaml start_balls; eye and floor point measured on the model), wide
      # enough for the start's +-0.04 rad joint jitter (seeds 1-12: eye within 5 cm, 42-50 deg;
      # the ground truth calls 11 of them view_high). A view at 37 deg from (0.28, 0, 0.66),
      # which no episode passes, made the start views read as top_down,
      # view_front or view_high about equally; trained on the start as view_front instead, the
      # IBVS to the 37-deg view and the one to view_steep took turns for 60 s (seed 1).
      view_high:
        kind: sphere
        eye: [0.41, 0.058, 0.835]
        target: [-0.062, 0.079, 0.34]
        radius: 0.05
        angle_deg: 5
        hand_inflation: 0.0
        count: 100
        seed: 22
        held_out_count: 40
        held_out_seed: 122
      view_steep:
        kind: sphere
        eye: [0.105, 0.0, 0.75]
        target: [-0.12, 0.0, 0.36]
        radius: 0.03
        angle_deg: 4
        hand_inflation: 0.0
        count: 100
        seed: 23
        held_out_count: 40
        held_out_seed: 123
      # down into the drawer from different heights (0.18..0.42 m from the floor point looked
      # at) over different places; new ball places every views_per_world views
      top_down:
        kind: range
        eye: [0.03, 0.0, 0.62]
        target: [-0.05, 0.0, 0.34]
        up: [-1.0, 0.0, 0.0]
        distance: [0.18, 0.42]
        azimuth_deg: 0
        elevation_deg: 0
        translate: [0.02, 0.10, 0.0]
        angle_deg: 3
        hand_inflation: 0.0
        count: 100
        seed: 24
        held_out_count: 40
        held_out_seed: 124
