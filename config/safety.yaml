# Safety envelope watched by the safety monitor (src/online_behavior_selection/safety/).
# Every entry outside it is a violation (but see external_force below); the count per kind is
# on /diagnostics and in the parameter /safety_monitor/violations that every evaluation record
# reports (must be 0).
# The controller enforces the same limits (config/controller.yaml) a little inside these, so a
# violation means an enforcement failed, not that a controller was fast. Units: SI.
max_joint_velocity: 0.55        # rad/s, any commanded joint velocity (controller caps at 0.5)
max_tool_speed: 0.25            # m/s, measured tool-origin speed (controller caps commands at 0.15)
tool_speed_window: 0.05         # s, the speed is the displacement over this window
max_contact_force: 80.0         # N, |F| of the compensated wrench (controller guard: 60 N)
contact_force_grace: 0.5        # s, the force may exceed the limit this long (guard reaction)
joint_limit_margin: 0.02        # rad, measured joints must stay this far inside the URDF limits
# A tool_speed, workspace or joint_limit entry that begins while |F| of the compensated wrench
# is above external_force, or within external_settle_time after, is counted apart as external
# (a push on the hand moved the arm: no command can prevent that) and reported, not a violation.
# Above the tasks' own contact forces, below the scenarios' pushes; the settle time covers the
# servo's swing back after a push (measured: doc/evaluation.md, "What the monitor counts").
external_force: 20.0            # N
external_settle_time: 1.5       # s
workspace:                      # m, tool origin in wam/base_link
  min: [-0.2, -1.0, -0.35]
  max: [1.3, 1.0, 1.4]
