# Feedback of the controller nodelet, published at a reduced rate.
Header header
uint32 command_sequence            # sequence of the ControllerCommand being executed
string active_controller
uint8 type                         # ControllerCommand type constants
float64 error_norm                 # controller's task-space error (pixels, m or N, per type)
float64[] joint_velocities         # last commanded joint velocities (rad/s)
bool saturated                     # a velocity limit, speed cap or joint-limit margin acted
bool holding
string hold_reason
