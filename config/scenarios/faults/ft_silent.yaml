# Fault: the FT sensor falls silent for 0.5 s during the approach. Expected: the
# controller holds "wrench stale" once /supervisor/wrench is older than wrench_timeout (0.1 s;
# the contact force guard needs it for every controller), the belief lists the wrench as
# stale, and the task resumes when the samples return.
task: drawer
events:
  - when: {time: 4.0}
    do: {silence_topic: {topic: fts, duration: 0.5}}
