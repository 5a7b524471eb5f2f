# No disturbance (the paper's undisturbed condition).
task: any
events: []
