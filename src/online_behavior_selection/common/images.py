"""Decoding sensor_msgs/Image and sensor_msgs/CompressedImage data to pixel arrays (OpenCV).

Works on anything shaped like those messages (rospy or rosbags): raw images by encoding, height,
width, step and data; compressed ones by format and data, in the layout of image_transport's
`compressed` plugin (`format = "<encoding>; jpeg compressed bgr8"`)."""

from __future__ import annotations

import cv2
import numpy as np

# raw encodings image_to_bgr reads -> channels per pixel
RAW_CHANNELS = {"bgr8": 3, "rgb8": 3, "bgra8": 4, "rgba8": 4, "mono8": 1}
# the encodings a compressed image can have been taken in
COMPRESSED_ENCODINGS = ("rgb8", "bgr8", "mono8")
_TO_BGR = {
    "rgb8": cv2.COLOR_RGB2BGR,
    "bgra8": cv2.COLOR_BGRA2BGR,
    "rgba8": cv2.COLOR_RGBA2BGR,
    "mono8": cv2.COLOR_GRAY2BGR,
}


class ImageError(ValueError):
    """An image cannot be decoded (or encoded); the message says why, in one line."""


def raw_pixels(msg) -> np.ndarray:
    """HxWxC uint8 view of a raw image's pixels in its own encoding (rows' padding dropped)."""
    channels = RAW_CHANNELS.get(msg.encoding)
    if channels is None:
        raise ImageError(f"unsupported encoding {msg.encoding!r}")
    if msg.height == 0 or msg.width == 0 or msg.step < msg.width * channels:
        raise ImageError(f"empty or inconsistent image {msg.width}x{msg.height} step {msg.step}")
    data = np.frombuffer(msg.data, np.uint8) if _is_bytes(msg.data) else np.asarray(msg.data)
    if data.size < msg.step * msg.height:
        raise ImageError(f"image data {data.size} B shorter than step*height")
    rows = data[: msg.step * msg.height].astype(np.uint8, copy=False).reshape(msg.height, msg.step)
    return rows[:, : msg.width * channels].reshape(msg.height, msg.width, channels)


def decode_compressed(fmt: str, data) -> tuple[np.ndarray, str]:
    """A compressed image's format and data -> (pixels, the encoding they are in: rgb8, bgr8 or
    mono8, the one the image was taken in). A format without `;` is taken as bgr8."""
    encoding = fmt.split(";")[0].strip() if ";" in fmt else "bgr8"
    if encoding not in COMPRESSED_ENCODINGS:
        raise ImageError(f"unsupported compressed image format {fmt!r}")
    flag = cv2.IMREAD_GRAYSCALE if encoding == "mono8" else cv2.IMREAD_COLOR
    buffer = np.frombuffer(data, np.uint8) if _is_bytes(data) else np.asarray(data, np.uint8)
    pixels = cv2.imdecode(buffer, flag)
    if pixels is None:
        raise ImageError(f"undecodable image data ({buffer.size} bytes, format {fmt!r})")
    if encoding == "rgb8":
        pixels = cv2.cvtColor(pixels, cv2.COLOR_BGR2RGB)
    return pixels, encoding


def image_to_bgr(msg) -> np.ndarray:
    """HxWx3 uint8 BGR array (a copy) of an Image or CompressedImage message."""
    if hasattr(msg, "format"):  # CompressedImage
        # the payload is BGR (or grey) whatever the camera's encoding: "... compressed bgr8"
        buffer = np.frombuffer(msg.data, np.uint8) if _is_bytes(msg.data) else np.asarray(msg.data)
        image = cv2.imdecode(buffer.astype(np.uint8, copy=False), cv2.IMREAD_COLOR)
        if image is None:
            raise ImageError(f"undecodable compressed image (format {msg.format!r})")
        return image
    pixels = raw_pixels(msg)
    conversion = _TO_BGR.get(msg.encoding)
    return cv2.cvtColor(pixels, conversion) if conversion is not None else pixels.copy()


def _is_bytes(data) -> bool:
    # rospy gives bytes, rosbags a numpy array
    return isinstance(data, bytes | bytearray | memoryview)
