"""Helpers every part of the package shares: geometry, atomic writes, image decoding, bag reading
and configuration checking. Pure: no rospy, no MuJoCo, so robot, simulator and tools can all use
them."""
