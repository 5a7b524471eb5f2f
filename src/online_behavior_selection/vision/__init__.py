"""Vision: bag-of-SIFT state classifier, tennis-ball detector, goal views, recording, training."""
