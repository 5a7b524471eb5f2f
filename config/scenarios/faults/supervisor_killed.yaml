# Fault: the supervisor process is shut down (as `rosnode kill`) during the approach; roslaunch
# respawns it (sim.launch restartable:=true, chosen by the episode runner for process faults).
# Expected: no /supervisor/wrench -> the controller holds "wrench stale" after wrench_timeout;
# the restarted supervisor tares, publishes a fresh belief and the task resumes.
task: drawer
events:
  - when: {time: 4.0}
    do: {kill_node: {node: /supervisor}}
