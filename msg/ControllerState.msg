# Feedback of the controller nodelet, published at a reduced rate (state_rate), and at once on
# the first tick of every new command (first_tick), so switch latency can be measured.
Header header                      # tick time (lockstep: stamp of the joint state ticked on)
uint32 command_sequence            # sequence of the ControllerCommand being executed
time command_stamp                 # header stamp of that ControllerCommand (0 = none yet)
bool first_tick                    # this is the first tick acting on command_sequence
string active_controller
uint8 type                         # ControllerCommand type constants
float64 error_norm                 # controller's task-space error (pixels, m or N, per type)
float64[] joint_velocities         # last commanded joint velocities (rad/s)
bool saturated                     # a velocity limit, speed cap, joint-limit margin, the contact force guard, the workspace box or the acceleration ramp acted
bool holding
string hold_reason
