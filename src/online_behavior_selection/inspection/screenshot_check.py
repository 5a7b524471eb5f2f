"""Checks on an rviz screenshot (pure, OpenCV): is the robot there, are the belief bars there?

Found by colour inside the 3D render area (the region of rviz's background colour), so panels
and the camera image cannot pass for them: the arm is a solid light-grey blob (grid lines and
text are thin and vanish under an erosion), the belief bars are the saturated blue and green of
inspection.node (BAR_RGBA, MAP_RGBA), which nothing else in the view has.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

BACKGROUND_RGB = (48, 48, 48)  # config/rviz/inspect.rviz Background Color


@dataclass(frozen=True)
class Expectation:
    min_robot_px: int = 3000
    min_bar_px: int = 150
    min_map_bar_px: int = 150


def render_area(rgb, background=BACKGROUND_RGB, tol=4):
    """(x0, y0, x1, y1) of the largest region of background colour, or None."""
    mask = np.all(np.abs(rgb.astype(int) - np.asarray(background)) <= tol, axis=2)
    # bridge the grid lines, text and objects that cut the background into pieces
    mask = cv2.morphologyEx(mask.astype(np.uint8), cv2.MORPH_CLOSE, np.ones((9, 9), np.uint8))
    n, _labels, stats, _c = cv2.connectedComponentsWithStats(mask, connectivity=4)
    if n <= 1:
        return None
    i = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
    x, y, w, h = stats[i, :4]
    if w < 100 or h < 100:
        return None
    return int(x), int(y), int(x + w), int(y + h)


def _hsv(rgb):
    return cv2.cvtColor(np.ascontiguousarray(rgb), cv2.COLOR_RGB2HSV)


def hue_pixels(rgb, hue_deg, tol_deg=12, min_sat=0.5, min_val=0.25):
    """Mask of saturated pixels within tol of a hue (degrees)."""
    h, s, v = cv2.split(_hsv(rgb))
    dh = np.abs(h.astype(int) * 2 - hue_deg)
    dh = np.minimum(dh, 360 - dh)
    return (dh <= tol_deg) & (s >= min_sat * 255) & (v >= min_val * 255)


def grey_blob_pixels(rgb, erosion=7):
    """Mask of solid light-grey regions (the arm), thin lines and glyphs removed."""
    _h, s, v = cv2.split(_hsv(rgb))
    mask = ((s < 0.15 * 255) & (v > 0.35 * 255) & (v < 0.97 * 255)).astype(np.uint8)
    return cv2.erode(mask, np.ones((erosion, erosion), np.uint8)).astype(bool)


def rgba_hue_deg(rgba):
    r, g, b = (int(round(255 * c)) for c in rgba[:3])
    return int(_hsv(np.array([[[r, g, b]]], np.uint8))[0, 0, 0]) * 2


def check_view(rgb, bar_rgba, map_rgba, expect=Expectation()):
    """Counts in the render area and the list of what is missing (empty = the view is right)."""
    area = render_area(rgb)
    if area is None:
        return {"render_area": None}, ["no rviz render area (background colour) in the image"]
    x0, y0, x1, y1 = area
    m = 6  # stay clear of the panels' borders
    view = rgb[y0 + m : y1 - m, x0 + m : x1 - m]
    counts = {
        "render_area": area,
        "robot_px": int(grey_blob_pixels(view).sum()),
        "bar_px": int(hue_pixels(view, rgba_hue_deg(bar_rgba)).sum()),
        "map_bar_px": int(hue_pixels(view, rgba_hue_deg(map_rgba)).sum()),
    }
    missing = []
    if counts["robot_px"] < expect.min_robot_px:
        missing.append(f"robot: {counts['robot_px']} grey px < {expect.min_robot_px}")
    if counts["bar_px"] < expect.min_bar_px:
        missing.append(f"belief bars: {counts['bar_px']} px < {expect.min_bar_px}")
    if counts["map_bar_px"] < expect.min_map_bar_px:
        missing.append(f"MAP bar: {counts['map_bar_px']} px < {expect.min_map_bar_px}")
    return counts, missing
