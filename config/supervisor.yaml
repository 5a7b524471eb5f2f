# Supervisor parameters (validated in src/online_behavior_selection/supervisor/params.py).
# Tool = FT sensor side of the hand: adapter, palm, fingers and camera. Values for the shipped
# URDF/simulator hand; measure yours (tare, then read the weight at two orientations).
tool_mass: 0.48              # kg below the sensor's measuring plane
tool_com: [0.0, 0.0, 0.08]   # m, in the sensor frame
sensor_to_tool: [0.0, 0.0, 0.125]   # wam/tool origin in the sensor frame (URDF: TOOL_OFFSET)
lowpass_cutoff_hz: 25.0      # first-order low-pass on the compensated wrench; 0 = off
tare_samples: 50             # samples averaged when taring (at start and on ~tare)
ft_max_abs_reading: 1000.0   # N or N*m; larger raw components are rejected as sensor faults
wrench_timeout: 0.1          # s without FT -> HOLD
pose_timeout: 0.2            # s without /wam/pose -> HOLD
image_timeout: 0.5           # s without images -> no vision evidence (listed as stale)
command_rate: 10.0           # Hz, steady repeat of the current ControllerCommand
reactive_margin: 0.0         # hysteresis, off as in the paper
reactive_min_dwell: 0.0
linear_confirmations: 1      # linear baseline: updates in a row before advancing (paper: 1)
