"""JPEG image codec in the format of image_transport's `compressed` plugin (pure, OpenCV).

Debian 12 ships image_transport without its plugins, so `republish compressed` is not
available; these functions produce and read the same sensor_msgs/CompressedImage layout
(`format = "<encoding>; jpeg compressed bgr8"`, JPEG bytes in `data`), so a bag recorded from a
real RealSense with compressed_image_transport replays through the same decompressor. Decoding
is common/images.py's decode_compressed.
"""

from __future__ import annotations

import cv2
import numpy as np

from ..common.images import COMPRESSED_ENCODINGS, ImageError


def compressed_format(encoding: str) -> str:
    return f"{encoding}; jpeg compressed {'mono8' if encoding == 'mono8' else 'bgr8'}"


def encode_jpeg(pixels: np.ndarray, encoding: str, quality: int) -> bytes:
    """Pixels in `encoding` (rgb8, bgr8 or mono8) -> JPEG bytes."""
    if encoding not in COMPRESSED_ENCODINGS:
        raise ImageError(f"cannot JPEG-compress encoding {encoding!r}")
    bgr = cv2.cvtColor(pixels, cv2.COLOR_RGB2BGR) if encoding == "rgb8" else pixels
    ok, data = cv2.imencode(".jpg", bgr, [cv2.IMWRITE_JPEG_QUALITY, int(quality)])
    if not ok:
        raise ImageError("OpenCV could not encode the image")
    return data.tobytes()


class RateLimiter:
    """Lets through at most one stamp per `min_period` s (0 = all). A stamp earlier than the
    last one accepted (a bag played again, a restarted clock) starts over. Stamps within 1 us
    of the period count as on it (float seconds of ns stamps)."""

    def __init__(self, min_period: float):
        self.min_period = float(min_period)
        self._last: float | None = None

    def accept(self, t: float) -> bool:
        if self._last is None or t < self._last or t - self._last >= self.min_period - 1e-6:
            self._last = t
            return True
        return False
