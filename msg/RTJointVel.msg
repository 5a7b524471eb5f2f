# Definition identical to wam_msgs/RTJointVel (same MD5, 9b1dee67c9ae4d5adf87be09d4bf02ef) so
# that the driver interface can be spoken without the barrett packages installed.
float32[] velocities
