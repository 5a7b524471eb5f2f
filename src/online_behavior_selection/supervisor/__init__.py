"""The supervisor: pure cores (no rospy) plus the thin node in `node.py`."""
