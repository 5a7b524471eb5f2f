# One detected tennis ball in the colour image.
float64 u                          # pixel centre (column)
float64 v                          # pixel centre (row)
float64 radius_px
geometry_msgs/Point position       # camera optical frame, metres (NaN when depth is missing)
float64 score
