# Tennis-ball detector parameters (loaded into the ball_detector node's private namespace by
# launch/vision.launch; every key is checked by vision/ball_detector.py BallDetectorParams).
backprojection_threshold: 90   # hysteresis low threshold on the H-S back-projection (0..255)
seed_threshold: 150            # a blob must contain pixels above this
smoothing_px: 5                # disc filter before thresholding
erode_iterations: 2            # erode-dilate (opening) against speckle
dilate_iterations: 2
kernel_px: 3
min_radius_px: 6.0
max_radius_px: 200.0
min_fill: 0.45                 # convex-hull area / enclosing circle: partial occlusion allowed
ball_radius_m: 0.0335          # for the 3-D centre and the depth-size check
radius_ratio_range: [0.5, 1.6] # pixel radius / radius predicted from depth
min_saturation: 60             # grey, white and black pixels never vote
min_value: 40
