# Fault: /wam/joint_states falls silent for 0.3 s. In lockstep the controller ticks
# once per joint state, so its command stream stops at once and the driver holds (0.3 s rule);
# with a timer (real robot) it holds "joint_states stale" after joint_state_timeout (0.05 s).
task: drawer
events:
  - when: {time: 4.0}
    do: {silence_topic: {topic: joint_states, duration: 0.3}}
