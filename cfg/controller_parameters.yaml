# The controller nodelet's start-up parameters, declared once: name, type, built-in default,
# range and meaning. Everything else is derived from this file by tools/controller_parameters.py:
#   - the C++ header controller_parameter_table.h (generated at build time): the built-in defaults
#     the core's structs initialise from, the list the nodelet reads (one ParamReader call per
#     entry) and the range checks (validateParams, the nodelet's own);
#   - cfg/Controller.cfg: the live parameters (`live:`), with these defaults and minimums;
#   - the Parameters section of doc/nodes/controller.md (`tools/controller_parameters.py page
#     --write`; test/unit/test_controller_parameters.py fails when the page differs);
#   - the check of config/controller.yaml (every key declared, of its type, within its range,
#     and the built-in default unless `shipped:` gives its value there).
#
# Per parameter:
#   key      private name (~key), nested sections joined with '/'
#   type     bool | int | double | string | double[] (any length) | double[N]
#   default  built-in value (.inf / -.inf allowed in lists)
#   range    optional: "> a", ">= a", "< a", "<= a", "(a, b]", "[a, b]", ... where a bound is a
#            number or another parameter's key of the same struct; on lists each element
#   choices  optional (strings): the allowed values
#   field    member of the group's C++ struct (NodeConfig of the nodelet, or CoreParams); by
#            default the group's field_prefix + the key without its key_prefix, '/' as '_'
#   doc      the meaning, as the page gives it (Markdown)
#   note     optional, after the default on the page, e.g. "off"
#   shipped  optional: config/controller.yaml's value where it is not the default
#   checked  optional: "tracking" = the range is checked by validateTracking (only while the
#            joint reference is on), not by the generated checks
#   live     optional: also a dynamic_reconfigure parameter: its group, description and, for a
#            list, the names of its elements (name = key with '/' as '_', + '_' + element)
#   read     optional: false = not read through the nodelet's parameter reader (documented only)

live_groups: [envelope, safety, impedance, ball_servo, ibvs]

groups:
  - title: "Node:"
    struct: node
    parameters:
      - key: rate
        type: double
        default: 500.0
        range: "(0, 2000]"
        doc: Hz of the command stream (the driver's 2 ms period). In lockstep every joint state is a tick instead; rate / state_rate is then still the number of ticks between `~state` messages.
      - key: state_rate
        type: double
        default: 50.0
        range: "(0, rate]"
        doc: Hz of `~state` and of the hand inflation refresh (every rate / state_rate ticks).
      - key: lockstep
        type: bool
        default: false
        doc: "simulation lockstep: one tick per joint state, ack on `lockstep_ack`, every colour frame acked on `lockstep_frame_ack`."
      - key: backend
        type: string
        default: wam_driver
        choices: [wam_driver, ros_control]
        doc: "`wam_driver` (`jnt_vel_cmd`, wam_msgs/RTJointVel) or `ros_control` (`velocity_controller/command`, std_msgs/Float64MultiArray)."
      - key: views_dir
        type: string
        default: ""
        doc: IBVS goal views, `<views_dir>/<view_id>/{color,depth}.png, view.yml`.
      - key: robot_description_param
        type: string
        default: robot_description
        field: robot_description
        doc: name of the URDF parameter, resolved in the node's namespace.
      - key: robot_description
        type: string
        private: false
        read: false
        doc: "the URDF (the parameter `~robot_description_param` names): chain, joint and velocity limits."
      - key: base_frame
        type: string
        default: wam/base_link
        field: frames.base
        doc: base link of the kinematic chain.
      - key: tool_frame
        type: string
        default: wam/tool
        field: frames.tool
        doc: tool link (the controlled point).
      - key: camera_frame
        type: string
        default: camera_color_optical_frame
        field: frames.camera
        doc: camera link, for IBVS and ball positions.
      - key: wrench_frame
        type: string
        default: wam/tool
        doc: frame the `wrench` input must have.
      - key: image_pair_tolerance
        type: double
        default: 0.02
        range: "> 0"
        doc: s within which colour and depth stamps pair.
      - key: diagnostics_period
        type: double
        default: 1.0
        range: "[0, 60]"
        doc: wall s between `/diagnostics` reports; 0 = none.
      - key: lockstep_detections_from
        type: string
        default: ""
        doc: "lockstep: global name of the ball detector (e.g. `/ball_detector`) whose detections of a frame must arrive before the frame is acked; empty = none."
      - key: detection_wait_timeout
        type: double
        default: 0.25
        range: "(0, 10]"
        doc: wall s a frame waits for those detections, then is acked anyway (counted).

  - title: "Input timeouts (an older input holds the arm until fresh data returns):"
    struct: core
    parameters:
      - key: joint_state_timeout
        type: double
        default: 0.05
        range: "> 0"
        doc: s.
      - key: wrench_timeout
        type: double
        default: 0.1
        range: "> 0"
        doc: s; only for IMPEDANCE and BALL_SERVO (and every controller while the contact-force guard is on).
      - key: image_timeout
        type: double
        default: 0.5
        range: "> 0"
        doc: s; only for IBVS.
      - key: command_timeout
        type: double
        default: 2.0
        range: ">= 0"
        doc: s a command stays valid without a repeat; 0 = never expires.

  - title: "Safety (always enforced; saturation is reported in `~state`):"
    struct: core
    field_prefix: "safety."
    parameters:
      - key: max_joint_velocity
        type: double
        default: 0.5
        range: "> 0"
        doc: rad/s cap per joint (the URDF limit applies if lower).
        live: {group: envelope, description: "rad/s cap per joint; may be lowered, never raised above its start-up value"}
      - key: max_linear_speed
        type: double
        default: 0.15
        range: "> 0"
        doc: m/s at the tool origin.
        live: {group: envelope, description: "m/s cap at the tool origin; lower only"}
      - key: max_angular_speed
        type: double
        default: 0.5
        range: "> 0"
        doc: rad/s of the tool.
        live: {group: envelope, description: "rad/s cap of the tool; lower only"}
      - key: joint_limit_margin
        type: double
        default: 0.05
        range: ">= 0"
        doc: rad kept free before every URDF joint limit.
      - key: joint_limit_recovery_gain
        type: double
        default: 6.0
        range: ">= 0"
        doc: "1/s: a joint a load pushed inside its margin moves back out at this times its depth; 0 = off."
      - key: dls_damping
        type: double
        default: 0.02
        range: ">= 0"
        doc: λ of the damped least-squares inverse.
      - key: dls_singular_region
        type: double
        default: 0.08
        range: ">= 0"
        doc: "singularity-adaptive damping: below this smallest singular value of the Jacobian, λ² grows by (1 − (σ_min/region)²)·dls_damping_max²; 0 = off."
      - key: dls_damping_max
        type: double
        default: 0.1
        range: ">= 0"
        doc: the largest added λ.
      - key: limit_avoidance_band
        type: double
        default: 0.4
        range: ">= 0"
        doc: "rad: a joint within it of a URDF limit is moved away in the Jacobian's null space (the tool twist kept); 0 = off."
      - key: limit_avoidance_gain
        type: double
        default: 1.0
        range: ">= 0"
        doc: 1/s times the joint's depth in the band.
      - key: resolve_clamped_joints
        type: bool
        default: false
        doc: "true: a joint over its velocity cap or margin ramp is fixed there and the twist solved again with the others, instead of one uniform scale for all joints."
      - key: max_contact_force
        type: double
        default: 0.0
        note: "off"
        shipped: 60.0
        range: ">= 0"
        doc: N of contact force above which the tool stops pushing and backs off along the force; while on, every controller needs a fresh wrench.
        live: {group: envelope, description: "N above which the tool backs off, 0 = off; lower only (0 only if off at start-up)"}
      - key: force_backoff_speed
        type: double
        default: 0.02
        range: ">= 0"
        doc: m/s away from the contact while the guard acts.
        live: {group: safety, description: "m/s away from the contact while the force guard acts"}
      - key: max_joint_acceleration
        type: double
        default: 0.0
        range: ">= 0"
        doc: rad/s² largest change of a joint's command per second; 0 = off. A HOLD always stops at once.
        live: {group: envelope, description: "rad/s^2 ramp on every joint command, 0 = off; lower only (0 only if off at start-up)"}
      - key: workspace/min
        type: double[3]
        default: [-.inf, -.inf, -.inf]
        note: "off"
        shipped: [-0.17, -0.97, -0.32]
        doc: m, lower corner of the box the tool origin stays in (`~base_frame`); controller.yaml's box is config/safety.yaml's 0.03 m in on every side.
      - key: workspace/max
        type: double[3]
        default: [.inf, .inf, .inf]
        note: "off"
        shipped: [1.27, 0.97, 1.37]
        doc: m, upper corner; each component above workspace/min's.
      - key: workspace_band
        type: double
        default: 0.05
        range: ">= 0"
        doc: "m: within it of a face, the speed toward the face ramps to zero at the face."
      - key: workspace_recovery_gain
        type: double
        default: 2.0
        range: ">= 0"
        doc: "1/s: outside the box the tool moves back in at least at this times its distance out."

  - title: |-
      Joint reference tracking (for drivers that only track joint velocities: the commanded velocities
      are integrated into a joint reference q_ref, and the stream sent is feedforward × command +
      position_gain (q_ref − q) + integral, with integral' = integral_gain (q_ref − q); per joint, chain
      order; off by default, `config/velocity_loop_controller.yaml` turns it on; doc/controllers.md,
      Velocity loop):
    struct: core
    key_prefix: reference_tracking/
    field_prefix: "tracking."
    parameters:
      - key: reference_tracking/position_gain
        type: double[]
        default: []
        note: "off"
        doc: "1/s per joint; empty or all zeros: off, and the other lists are not used. On: one per joint, ≥ 0."
      - key: reference_tracking/integral_gain
        type: double[]
        default: [9.0, 9.0, 9.0, 9.0, 4.0, 9.0, 0.25]
        doc: 1/s² per joint, ≥ 0.
      - key: reference_tracking/max_error
        type: double[]
        default: [0.02, 0.02, 0.03, 0.03, 0.05, 0.05, 0.1]
        doc: rad q_ref may lead the measured joint (a push drags it along); > 0 where a position gain is.
      - key: reference_tracking/max_integral
        type: double[]
        default: [0.2, 0.2, 0.3, 0.3, 0.4, 0.4, 0.4]
        doc: rad/s bound of each integral.
      - key: reference_tracking/leak
        type: double
        default: 0.2
        range: ">= 0"
        checked: tracking
        doc: 1/s at which q_ref relaxes toward the measured joints.
      - key: reference_tracking/feedforward
        type: double
        default: 0.1
        range: "[0, 1]"
        checked: tracking
        doc: "share of the command sent straight through (the rest reaches the arm through the reference); 1: all of it."

  - title: "IMPEDANCE (Cartesian impedance and hybrid force control):"
    struct: core
    key_prefix: impedance/
    field_prefix: "impedance."
    parameters:
      - key: impedance/default_stiffness
        type: double[6]
        default: [300.0, 300.0, 300.0, 10.0, 10.0, 10.0]
        range: ">= 0"
        doc: N/m and N m/rad of the held axes where the command gives 0.
        live:
          group: impedance
          elements: [x, y, z, rx, ry, rz]
          description: "N/m or N m/rad of tool axis {element} where the command gives 0"
      - key: impedance/linear_damping
        type: double
        default: 100.0
        range: "> 0"
        doc: "N s/m: held axes move at (K e + F) / D."
        live: {group: impedance, description: "N s/m: held axes move at (K e + F) / D"}
      - key: impedance/angular_damping
        type: double
        default: 5.0
        range: "> 0"
        doc: N m s/rad.
        live: {group: impedance, description: "N m s/rad"}
      - key: impedance/force_gain
        type: double
        default: 0.004
        range: ">= 0"
        doc: m/s per N of force error on force-servoed axes.
        live: {group: impedance, description: "m/s per N of force error on force-servoed axes"}
      - key: impedance/torque_gain
        type: double
        default: 0.05
        range: ">= 0"
        doc: rad/s per N m of torque error.
        live: {group: impedance, description: "rad/s per N m of torque error on force-servoed axes"}
      - key: impedance/force_deadband
        type: double
        default: 1.0
        range: ">= 0"
        doc: N the compliance of held axes ignores (sensor noise).
        live: {group: impedance, description: "N of contact force the compliance of held axes ignores"}
      - key: impedance/torque_deadband
        type: double
        default: 0.1
        range: ">= 0"
        doc: N m.
        live: {group: impedance, description: "N m of contact torque the compliance of held axes ignores"}
      - key: impedance/center_reach
        type: double
        default: 0.30
        range: "> 0"
        doc: "m: `center_on_ball` follows the detection ahead of the tool origin along tool x, at most this far."
      - key: impedance/center_window
        type: double
        default: 0.05
        range: ">= 0"
        doc: m along tool y from where the hand is held within which that detection must be.
      - key: impedance/contact_center_gain
        type: double
        default: 0.5
        range: ">= 0"
        doc: "`center_on_contact`: m/s of tool y per N m of Tz past the deadband."
        live: {group: impedance, description: "center_on_contact: m/s of tool y per N m of Tz past the deadband"}
      - key: impedance/contact_center_min_force
        type: double
        default: 6.0
        range: "> 0"
        doc: N of −Fx from which the centring acts.
        live: {group: impedance, description: "center_on_contact: N of -Fx from which the centring acts"}
      - key: impedance/contact_center_deadband
        type: double
        default: 0.01
        range: ">= 0"
        doc: N m of Tz ignored.
      - key: impedance/contact_center_max_speed
        type: double
        default: 0.05
        range: "> 0"
        doc: m/s at most.
        live: {group: impedance, description: "center_on_contact: m/s at most"}
      - key: impedance/contact_center_max_lead
        type: double
        default: 0.02
        range: "> 0"
        doc: m the rest place may lead the tool sideways (against a wall the hand presses with at most stiffness × this).

  - title: "BALL_SERVO:"
    struct: core
    key_prefix: ball_servo/
    field_prefix: "ball."
    parameters:
      - key: ball_servo/xy_gain
        type: double
        default: 1.0
        range: ">= 0"
        doc: 1/s, horizontal servo of the tool over the ball.
        live: {group: ball_servo, description: "1/s, horizontal servo of the tool over the ball"}
      - key: ball_servo/orientation_gain
        type: double
        default: 1.0
        range: ">= 0"
        doc: 1/s, tool z toward world −z.
        live: {group: ball_servo, description: "1/s, tool z toward world -z"}
      - key: ball_servo/max_xy_speed
        type: double
        default: 0.08
        range: "> 0"
        doc: m/s.
        live: {group: ball_servo, description: "m/s of the horizontal servo"}
      - key: ball_servo/force_guard
        type: double
        default: 8.0
        range: "> 0"
        doc: N of |F| that stops the descent.
        live: {group: ball_servo, description: "N of contact force that stops the descent"}
      - key: ball_servo/detection_timeout
        type: double
        default: 0.5
        range: "> 0"
        doc: s; older detections are not servoed on.
      - key: ball_servo/descend_within
        type: double
        default: 0.03
        range: "> 0"
        doc: m of horizontal error within which the tool descends.
      - key: ball_servo/approach_height
        type: double
        default: 0.2
        range: "> 0"
        doc: m of the tool origin above the ball while off target.
      - key: ball_servo/approach_band
        type: double
        default: 0.05
        range: "> 0"
        doc: "m: lower than approach_height minus this and off target, rise before moving sideways."
      - key: ball_servo/search_height
        type: double
        default: 0.32
        range: ">= ball_servo/approach_height"
        doc: m above the last ball seen while no ball is remembered (the camera sees more of the drawer floor).
      - key: ball_servo/search_forward
        type: double
        default: 0.25
        range: ">= 0"
        doc: "m of horizontal travel along where the camera looked before any ball has been seen; 0: hold."
      - key: ball_servo/search_sweep
        type: double
        default: 0.24
        range: ">= 0"
        doc: "m: with no ball in view, targeted or remembered, sweep at search_height along the front plate to ±search_step, ±2 search_step, … up to this about the last ball's place; 0: hold."
      - key: ball_servo/search_step
        type: double
        default: 0.12
        range: "> 0"
        doc: m between sweep places.
      - key: ball_servo/seen_memory
        type: double
        default: 60.0
        range: ">= 0"
        doc: s every ball seen is remembered (base frame), to look for it again from search_height; 0 = off.
      - key: ball_servo/looked_for
        type: double
        default: 1.0
        range: "> 0"
        doc: s over a remembered ball with nothing in view before it is forgotten.
      - key: ball_servo/seen_max_tilt
        type: double
        default: 0.5
        range: "> 0"
        doc: "rad: balls are remembered only with the camera within this of looking straight down."
      - key: ball_servo/foremost_along_offset
        type: bool
        default: true
        doc: "with a target offset, take the ball foremost along the slide rather than the one closest to where the tool aims (false: the paper's closest ball)."
      - key: ball_servo/hold_heading
        type: bool
        default: true
        doc: "hold the horizontal heading of tool x that the tool had when the servo first ran after an IBVS controller; false: only tool z is servoed, the yaw is free."
      - key: ball_servo/target_memory
        type: double
        default: 5.0
        range: ">= 0"
        doc: s a ball that left the view is still servoed on (base frame).
      - key: ball_servo/same_ball
        type: double
        default: 0.04
        range: "> 0"
        doc: "m: detections farther from the remembered ball are other balls."
      - key: ball_servo/blocked_after
        type: double
        default: 2.0
        range: "> 0"
        doc: s guarded over the target before its approach counts as blocked (next ball).
      - key: ball_servo/blocked_memory
        type: double
        default: 30.0
        range: ">= 0"
        doc: s a blocked ball is skipped.
      - key: ball_servo/ball_radius
        type: double
        default: 0.0335
        range: "> 0"
        doc: m, for depth from the apparent size when a detection has no 3-D position.

  - title: "IBVS:"
    struct: core
    key_prefix: ibvs/
    field_prefix: "ibvs."
    parameters:
      - key: ibvs/default_gain
        type: double
        default: 0.5
        range: "> 0"
        doc: λ (1/s) when the command's servo_gain is 0.
        live: {group: ibvs, description: "lambda (1/s) of the servo law when the command gives servo_gain 0"}
      - key: ibvs/ratio_test
        type: double
        default: 0.6
        range: "(0, 1]"
        doc: Lowe's ratio test on SIFT matches (the paper's value).
      - key: ibvs/outlier_check
        type: string
        default: pnp
        choices: [pnp, fundamental]
        doc: "which matches enter the feature memory: `pnp` (those one rigid camera motion from the goal view explains, PnP RANSAC on its 3-D points) or `fundamental` (epipolar test; the drawer task's override file sets it)."
      - key: ibvs/inlier_reprojection_px
        type: double
        default: 8.0
        range: "> 0"
        doc: "`pnp`: px beyond which a reprojected match is an outlier."
      - key: ibvs/image_scale
        type: double
        default: 0.5
        range: "(0, 1]"
        doc: SIFT runs on the image scaled by this (about 4× faster at 0.5).
      - key: ibvs/sift_features
        type: int
        default: 1000
        range: ">= 0"
        doc: keypoints per image; 0 = all.
      - key: ibvs/min_features
        type: int
        default: 4
        range: ">= 3"
        doc: fewer usable features hold the arm.
      - key: ibvs/max_features
        type: int
        default: 16
        range: ">= ibvs/min_features"
        doc: point features in the servo law (the tick time grows with it).
      - key: ibvs/memory_max_age
        type: double
        default: 60.0
        range: "> 0"
        doc: s after which remembered 3-D feature positions are dropped.
      - key: ibvs/min_depth
        type: double
        default: 0.05
        range: ">= 0"
        doc: m; nearer points (or behind the camera) are not used.
      - key: ibvs/law_timeout
        type: double
        default: 0.02
        range: "> 0"
        doc: "s: outside lockstep, a servo-law result (own thread) older than this holds."
      - key: ibvs/law_damping
        type: double
        default: 0.1
        range: ">= 0"
        doc: μ of the law's damped inverse (LᵀL + μ²I)⁻¹Lᵀ; 0 = pseudo-inverse.
        live: {group: ibvs, description: "mu of the damped inverse of the servo law, 0 = pseudo-inverse"}
      - key: ibvs/twist_time_constant
        type: double
        default: 0.15
        range: ">= 0"
        doc: s, low-pass on the IBVS twist (each frame steps the law); 0 = off.
        live: {group: ibvs, description: "s, low-pass on the IBVS twist, 0 = off"}
      - key: ibvs/max_joint_acceleration
        type: double
        default: 0.0
        range: ">= 0"
        doc: rad/s² ramp on the joint commands while an IBVS runs (controllers switched to from it are not ramped by it); 0 = only `~max_joint_acceleration`.
        live: {group: ibvs, description: "rad/s^2 ramp on the joint commands while an IBVS runs, 0 = only max_joint_acceleration"}
