# Fault: the wrist camera falls silent for 1.5 s during the IBVS approach. Expected:
# IBVS holds "images stale" after image_timeout (0.5 s); the belief lists the image as stale
# (the FT evidence alone carries on); the approach resumes when the frames return.
task: drawer
events:
  - when: {time: 3.0}
    do: {silence_topic: {topic: camera, duration: 1.5}}
