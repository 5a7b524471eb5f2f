"""MuJoCo simulation of the WAM, soft hand, wrist camera, FT sensor and drawer world.

Pure cores (no rospy): textures, model_builder (the MjModel from the
URDF), world (the running world), camera (rendering), ft_sensor, driver_rules, scenario,
ground_truth, kinematics; the world file's reading and the furniture's dimensions are the robot
side's too, in common/ (world_description, config_check).
The rospy node `wam_sim` is node.py, composing one module per role: driver_interface (wam_node's
topics and services), camera_pipeline, ground_truth_publisher and lockstep_server. The node
`fault_injector` (fault_injector.py) carries out a scenario's process faults.
"""
