Header header                      # stamp and frame of the image they came from
BallDetection[] balls
