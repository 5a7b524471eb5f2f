"""JPEG image codec in the format of image_transport's `compressed` plugin (pure, OpenCV).

Debian 12 ships image_transport without its plugins, so `republish compressed` is not
available; these functions produce and read the same sensor_msgs/CompressedImage layout
(`format = "<encoding>; jpeg compressed bgr8"`, JPEG bytes in `data`), so a bag recorded from a
real RealSense with compressed_image_transport replays through the same decompressor.
"""

from __future__ import annotations

import cv2
import numpy as np

COLOUR_ENCODINGS = ("rgb8", "bgr8", "mono8")


class CodecError(ValueError):
    pass


def compressed_format(encoding: str) -> str:
    return f"{encoding}; jpeg compressed {'mono8' if encoding == 'mono8' else 'bgr8'}"


def encode_jpeg(pixels: np.ndarray, encoding: str, quality: int) -> bytes:
    """Pixels in `encoding` (rgb8, bgr8 or mono8) -> JPEG bytes."""
    if encoding not in COLOUR_ENCODINGS:
        raise CodecError(f"cannot JPEG-compress encoding {encoding!r}")
    bgr = cv2.cvtColor(pixels, cv2.COLOR_RGB2BGR) if encoding == "rgb8" else pixels
    ok, data = cv2.imencode(".jpg", bgr, [cv2.IMWRITE_JPEG_QUALITY, int(quality)])
    if not ok:
        raise CodecError("OpenCV could not encode the image")
    return data.tobytes()


def decode_compressed(fmt: str, data: bytes) -> tuple[np.ndarray, str]:
    """CompressedImage format and data -> (pixels, encoding it was taken in)."""
    encoding = fmt.split(";")[0].strip() if ";" in fmt else "bgr8"
    if encoding not in COLOUR_ENCODINGS:
        raise CodecError(f"unsupported compressed image format {fmt!r}")
    flag = cv2.IMREAD_GRAYSCALE if encoding == "mono8" else cv2.IMREAD_COLOR
    pixels = cv2.imdecode(np.frombuffer(data, dtype=np.uint8), flag)
    if pixels is None:
        raise CodecError(f"undecodable image data ({len(data)} bytes, format {fmt!r})")
    if encoding == "rgb8":
        pixels = cv2.cvtColor(pixels, cv2.COLOR_BGR2RGB)
    return pixels, encoding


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
