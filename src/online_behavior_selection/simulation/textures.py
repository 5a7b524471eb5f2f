"""Deterministic procedural textures rich in corners and blobs, so SIFT finds stable features.

Plain gradients give SIFT nothing; random filled circles, rectangles and polygons of many sizes
and contrasts give it blobs at every scale and corners. The palette leaves out the tennis
balls' yellow-green hues so a colour-histogram ball detector is not fooled by the furniture.
"""

import cv2
import numpy as np

# OpenCV hue range (0..180) of fluorescent yellow-green that no texture may use.
BALL_HUE_RANGE = (25, 55)


def _colour(rng, value_lo=30, value_hi=235):
    while True:
        hue = int(rng.integers(0, 180))
        if not BALL_HUE_RANGE[0] <= hue <= BALL_HUE_RANGE[1]:
            break
    hsv = np.uint8([[[hue, int(rng.integers(40, 230)), int(rng.integers(value_lo, value_hi))]]])
    return tuple(int(c) for c in cv2.cvtColor(hsv, cv2.COLOR_HSV2RGB)[0, 0])


def feature_texture(seed, size=256, base_rgb=(140, 120, 100), shapes=130):
    """An RGB uint8 (size, size, 3) image of random shapes on a wood-like base, fixed by seed."""
    rng = np.random.default_rng(seed)
    img = np.empty((size, size, 3), np.uint8)
    img[:] = base_rgb
    # grain: low-contrast stripes so that large areas are not flat either
    stripes = (8 * np.sin(np.arange(size) / 5.0 + rng.uniform(0, 6))).astype(np.int16)
    img = np.clip(img.astype(np.int16) + stripes[None, :, None], 0, 255).astype(np.uint8)
    for _ in range(shapes):
        kind = rng.integers(0, 3)
        centre = (int(rng.integers(0, size)), int(rng.integers(0, size)))
        extent = int(rng.integers(4, size // 10))
        colour = _colour(rng)
        if kind == 0:
            cv2.circle(img, centre, extent, colour, -1, lineType=cv2.LINE_AA)
        elif kind == 1:
            corner = (centre[0] + int(rng.integers(4, 2 * extent)), centre[1] + extent)
            cv2.rectangle(img, centre, corner, colour, -1)
        else:
            pts = rng.integers(-extent, extent, size=(3, 2)) + np.array(centre)
            cv2.fillPoly(img, [pts.astype(np.int32)], colour, lineType=cv2.LINE_AA)
    return img
