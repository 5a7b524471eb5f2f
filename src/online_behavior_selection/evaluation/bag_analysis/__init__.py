"""Analyses of recorded episode bags (no ROS runtime; rosbags): `bag_analysis SUBCOMMAND BAG`.

  wrench-map             the processed wrench and the MAP state per window and per true phase
  ball-attempts          where the balls are relative to the hand over a ball episode
  ball-detections        detected against true ball positions, in the tool frame
  jacobian-conditioning  how close the arm came to a singularity
  tool-speed             commanded against measured tool speed

Bags from `python -m online_behavior_selection.evaluation.episode ... --bag` have every topic
these read. Ground truth is read for analysis only. Under evaluation/ because two analyses
evaluate the URDF model's Jacobian with the simulator's MuJoCo model.
"""
