# Fault: the controller nodelet is unloaded from its manager during the approach; its loader
# (respawn) loads it again. Expected: the joint velocity stream stops at once (the driver holds
# after 0.3 s without commands), the reloaded controller holds until it has fresh inputs and
# the next command, then the task resumes.
task: drawer
events:
  - when: {time: 4.0}
    do: {unload_nodelet: {manager: /nodelet_manager, nodelet: /controller}}
