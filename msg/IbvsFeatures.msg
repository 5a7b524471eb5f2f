# The IBVS features the controller servoes on, as drawn on the image of `header.stamp`
# (header.frame_id: the colour camera's optical frame; pixels of that image's camera_info).
# Published by the controller nodelet's image thread when someone subscribes; for display.
Header header
string target_view
# Per feature: where it projects in this image, where the goal view has it, and whether it was
# matched in this image (true) or predicted from the 3-D feature memory (false).
float32[] u
float32[] v
float32[] goal_u
float32[] goal_v
bool[] observed_now
