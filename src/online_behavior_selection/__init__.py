"""Online behaviour selection for robust manipulation (Baum & Brock) on a Barrett WAM.

Sub-packages, one per part of the architecture:
  supervisor  - HMM task-state filter, measurement models, selectors, the rospy supervisor node
  vision      - bag-of-SIFT SVM, ball detector, recording and training tools
  simulation  - MuJoCo WAM/drawer/hand/camera/FT world speaking the wam_node interface
  evaluation  - episodes and the paper's experiment
The C++ controllers live in src/controllers/ and include/online_behavior_selection/controllers/.
"""
