"""Camera overlay for rviz (pure OpenCV drawing): ball blobs, IBVS feature/goal pairs, text.

Colours are BGR-independent: the image is drawn in its own channel order, callers pass the
encoding's order through `rgb`.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

BALL_RGB = (255, 0, 255)  # magenta: absent from the textures and from the balls themselves
FEATURE_RGB = (0, 255, 255)
GOAL_RGB = (255, 255, 0)
TEXT_RGB = (255, 255, 255)


@dataclass(frozen=True)
class BallBlob:
    u: float
    v: float
    radius_px: float
    score: float


def _colour(rgb, is_rgb):
    return tuple(int(c) for c in (rgb if is_rgb else rgb[::-1]))


def draw_overlay(image, balls=(), feature_pairs=(), lines=(), is_rgb=True):
    """A copy of `image` (H×W×3 uint8) with the detections and text drawn on it.

    balls: BallBlob; feature_pairs: ((u, v) current, (u, v) goal) of matched IBVS features;
    lines: text lines, top left on a dark band so they stay readable on any texture."""
    out = np.ascontiguousarray(image).copy()
    h, w = out.shape[:2]
    for b in balls:
        if not all(np.isfinite([b.u, b.v, b.radius_px])):
            continue
        c = (int(round(b.u)), int(round(b.v)))
        cv2.circle(out, c, max(2, int(round(b.radius_px))), _colour(BALL_RGB, is_rgb), 2)
        cv2.drawMarker(out, c, _colour(BALL_RGB, is_rgb), cv2.MARKER_CROSS, 10, 2)
        cv2.putText(
            out,
            f"{b.score:.2f}",
            (c[0] + 6, c[1] - 6),
            cv2.FONT_HERSHEY_SIMPLEX,
            0.45,
            _colour(BALL_RGB, is_rgb),
            1,
            cv2.LINE_AA,
        )
    for cur, goal in feature_pairs:
        p, g = tuple(int(round(x)) for x in cur), tuple(int(round(x)) for x in goal)
        cv2.line(out, p, g, _colour(GOAL_RGB, is_rgb), 1, cv2.LINE_AA)
        cv2.circle(out, p, 3, _colour(FEATURE_RGB, is_rgb), -1)
        cv2.drawMarker(out, g, _colour(GOAL_RGB, is_rgb), cv2.MARKER_TILTED_CROSS, 7, 1)
    if lines:
        band = 8 + 20 * len(lines)
        out[: min(band, h)] = (out[: min(band, h)] * 0.4).astype(np.uint8)
        for i, text in enumerate(lines):
            cv2.putText(
                out,
                text[: max(1, w // 9)],
                (6, 20 + 20 * i),
                cv2.FONT_HERSHEY_SIMPLEX,
                0.5,
                _colour(TEXT_RGB, is_rgb),
                1,
                cv2.LINE_AA,
            )
    return out


def status_lines(map_state=None, probability=None, selected=None, controller_state=None):
    """The text of the overlay: belief and controller, each line only when known."""
    lines = []
    if map_state:
        lines.append(
            f"MAP {map_state}" + (f" p={probability:.2f}" if probability is not None else "")
        )
    if selected:
        lines.append(f"selected {selected}")
    if controller_state:
        lines.append(controller_state)
    return lines
