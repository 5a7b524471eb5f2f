# Supervisor parameters (validated in src/online_behavior_selection/supervisor/params.py).
# Tool = everything the sensor carries: its tool-side plate, adapter, palm, fingers and camera.
# Measured through the simulated sensor at rest in nine poses and inflations
# (tools/sim_tracking_probe.py --tool-load): 0.786 kg at [0.009, -0.006, 0.072] m. The tasks'
# FT models are fitted to wrenches compensated with these values
# (python -m online_behavior_selection.supervisor.ft_fit; doc/design_notes.md, "Fitted FT
# models"): measure yours as above, then refit the models from your own bags.
tool_mass: 0.786            # kg
tool_com: [0.009, -0.006, 0.072]   # m, in the sensor frame
sensor_to_tool: [0.0, 0.0, 0.125]   # wam/tool origin in the sensor frame (URDF: TOOL_OFFSET)
lowpass_cutoff_hz: 25.0      # first-order low-pass on the compensated wrench; 0 = off
# Hz of HMM updates (A per update), each on the mean wrench of its cycle; 0 = one update per FT
# sample (500 Hz, the paper). 30 Hz, the camera's rate: per sample, the IBVS's own shake (up to
# 1 N at 500 Hz) outvoted the 30 Hz vision and flipped the MAP into the fitted contact states
# during the approach (undisturbed seed 1 stayed in free space, 117 MAP changes); on the cycle
# mean it opened with 10 (doc/design_notes.md, "Filter rate").
filter_rate: 30.0
tare_samples: 50             # samples averaged when taring (at start and on ~tare)
ft_max_abs_reading: 1000.0   # N or N*m; larger raw components are rejected as sensor faults
wrench_timeout: 0.1          # s without FT -> HOLD
pose_timeout: 0.2            # s without /wam/pose -> HOLD
image_timeout: 0.5           # s without images -> no vision evidence (listed as stale)
command_rate: 10.0           # Hz, steady repeat of the current ControllerCommand
reactive_margin: 0.0         # hysteresis, off as in the paper
reactive_min_dwell: 0.0
linear_confirmations: 1      # linear baseline: comparisons in a row before advancing (paper: 1)
# linear baseline: s of sample time one comparison is made on (mean FT and mean vision
# log-likelihood over the window); 0 = every update on its own (one filter cycle; with
# filter_rate 0 one 500 Hz FT sample, the paper's rule). The drawer task ships 1.0 s
# (config/tasks/drawer_opening_supervisor.yaml, loaded over this file: on single 30 Hz cycles
# its linear baseline grasped before the fingers reached the bar, 0 of 2 undisturbed; with
# the 1 s mean 3 of 5; doc/design_notes.md, "The linear baseline")
linear_window: 0.0
# HMM A_ii for every state; 0 = the task file's transition model (live-tunable, like the
# hysteresis, filter rate, low-pass, timeouts and command rate: cfg/Supervisor.cfg)
self_probability: 0.0
# the operator (doc/nodes/supervisor.md): full = the selected state's controller runs at once;
# confirm = a change of selected state holds until ~confirm, pausing after confirm_timeout s
autonomy: full
confirm_timeout: 30.0
