"""Episodes in the simulator and the paper's experiment (reactive vs linear under disturbance)."""
