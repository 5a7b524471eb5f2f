# The ball task's supervisor parameters over config/supervisor.yaml (launch/graph.launch and
# launch/replay.launch load config/tasks/<task>_supervisor.yaml after it). The linear baseline
# compares on each filter update (linear_window 0): the drawer's 1 s window was not measured
# on this task, and its bag replays (test/rostest/bag_balls_*_linear.test) then never reached
# top_down.
linear_window: 0.0
