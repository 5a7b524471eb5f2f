# The supervisor's filtered belief over a task's discrete states, published at every update.
Header header
string task                        # task file's `task` name
string method                      # reactive | linear
string[] states                    # state names, in task-file order
float64[] probabilities            # filtered posterior, sums to 1
float64[] ft_log_likelihood        # per state; NaN where FT gave no evidence this step
float64[] vision_log_likelihood    # per state; NaN where vision gave no evidence this step
string map_state                   # argmax of probabilities
string active_controller           # controller of the selected state (linear: current node)
string[] stale_inputs              # inputs older than their timeout (e.g. "wrench", "image")
# The operator (supervisor services ~pin_state, ~release, ~pause, ~resume, ~confirm; doc/nodes/supervisor.md)
string autonomy                    # full | confirm
string operator_mode               # '' (autonomous) | pinned | paused | waiting (for ~confirm)
string operator_state              # pinned: the pinned state; waiting: the state proposed
string operator_source             # who asked for the mode ('' when autonomous)
