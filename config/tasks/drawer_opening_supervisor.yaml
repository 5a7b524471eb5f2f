# The drawer task's supervisor parameters over config/supervisor.yaml (launch/graph.launch and
# launch/replay.launch load config/tasks/<task>_supervisor.yaml after it).
#
# The linear baseline compares each node with the next on the mean FT and mean vision
# log-likelihood of every 1 s of sample time (30 filter cycles at filter_rate 30). On single
# 30 Hz cycles (linear_window 0) it went to grasp_and_pull 0.43-0.44 s into the slide, on a
# burst of cycles that fit handle_grasped better than the sliding contact before the fingers
# reach the bar (up to 6 in a row), and lost the handle: undisturbed seeds 1-2 failed, 6 such
# cycles in a row (linear_confirmations 6) failed seeds 1-4, 30 in a row (1 s) opened seed 2 but
# held seed 1 in free space until 31 s on the vision's free space / pre-grasp flicker. The 1 s
# mean opened 3 of 5 undisturbed (seeds 2, 4, 5); seeds 1 and 3 failed on its latency at the
# plate: the approach pressed on for a window after the touch, and the first slide window
# read the pressed hand as the handle (doc/design_notes.md, "The linear baseline").
# linear_window 0 with filter_rate 0 is the paper's literal per-sample rule.
linear_window: 1.0
