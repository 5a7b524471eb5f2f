# Exactly one controller to run, with its parameters. Sent by the supervisor whenever the
# selection changes and at a steady low rate besides. All vectors are in the end-effector
# (tool) frame of the task file's frame convention unless stated otherwise.
uint8 HOLD = 0          # zero joint velocity
uint8 IBVS = 1          # image-based visual servoing to a recorded goal view
uint8 BALL_SERVO = 2    # EE pointing down, descend, x-y servo over the closest ball
uint8 IMPEDANCE = 3     # admittance-style impedance: motion + stiffness + force servo

Header header
uint32 sequence                    # increments with every change of selection
string state                       # task state whose controller this is
string controller                  # controller name from the task file
uint8 type

# IBVS
string target_view                 # goal-view id (file stem under the task's view directory)
float64 servo_gain                 # lambda of the servo law (1/s); 0 = nodelet default

# motion (IMPEDANCE, BALL_SERVO)
geometry_msgs/Vector3 motion_direction   # unit vector, tool frame
float64 speed                      # m/s along motion_direction
float64 motion_delay               # s (IMPEDANCE): no motion along motion_direction for this long
                                   # after the controller starts (force servo and springs act; e.g.
                                   # the fingers close first); 0 = at once

# BALL_SERVO: where the tool origin goes relative to the closest ball, tool frame; only its
# horizontal part (base x-y) is servoed. Zero = centred over the ball. The soft hand picks up
# with the tool behind the ball (e.g. [-0.13, 0, 0]: palm side, tool x, toward the ball).
geometry_msgs/Vector3 target_offset

# IMPEDANCE: the tool's lateral axis (tool y) keeps the detected ball ahead of the hand (tool +x)
# on the tool's x-z plane instead of a spring to the start pose: the slide pushes a ball that
# drifts sideways straight ahead of the fingers. Without a fresh detection the spring holds where
# the last one left the hand.
bool center_on_ball

# IMPEDANCE: while something ahead presses back along tool x (-Fx at least the controller's
# impedance/contact_center_min_force) and before the motion along motion_direction starts, the
# lateral rest place (tool y) moves at impedance/contact_center_gain times the torque about tool z:
# a contact off the hand's axis twists the hand, so the hand slides sideways until the contact
# (a ball pressed against the drawer's front plate) is centred between the fingers.
bool center_on_contact

# force servoing (IMPEDANCE, BALL_SERVO): desired wrench of the environment on the tool
# (Fx Fy Fz Tx Ty Tz, N and N·m, tool frame) on the axes flagged in wrench_servo_axes
float64[6] desired_wrench
bool[6] wrench_servo_axes
float64[6] stiffness               # N/m, N·m/rad holding the non-moving, non-servoed axes

float64 hand_inflation             # soft hand, 0 = deflated .. 1 = fully inflated; < 0 = keep as is (HOLD)
string reason                      # why HOLD (empty otherwise)
