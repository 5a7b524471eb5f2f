"""MuJoCo simulation of the WAM, soft hand, wrist camera, FT sensor and drawer world.

Pure cores (no rospy): params, world_params, textures, model_builder (the MjModel from the
URDF), world (the running world), camera (rendering), ft_sensor, driver_rules, scenario,
ground_truth, kinematics.
The rospy node `wam_sim` is node.py, composing one module per role: driver_interface (wam_node's
topics and services), camera_pipeline, ground_truth_publisher and lockstep_server. The node
`fault_injector` (fault_injector.py) carries out a scenario's process faults.
"""
