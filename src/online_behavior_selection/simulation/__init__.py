"""MuJoCo simulation of the WAM, soft hand, wrist camera, FT sensor and drawer world.

Pure cores (no rospy): params, textures, world, camera, driver_rules, scenario, ground_truth.
The rospy node `wam_sim` is node.py.
"""
