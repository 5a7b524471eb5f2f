"""image_compressor / image_decompressor: sensor_msgs/Image <-> CompressedImage (JPEG).

image_compressor: `image` (Image) -> `image/compressed` (CompressedImage), at most `~max_rate`
Hz (0 = every frame), JPEG `~jpeg_quality` (1..100). For recording bags of a few MB.
image_decompressor: `image/compressed` -> `image` (Image), for replaying such bags (or bags of
a real camera recorded with compressed_image_transport) into nodes that take raw images.
Remap `image` to the raw topic, e.g. image:=/camera/color/image_raw.
"""

from __future__ import annotations

import sys

import rospy
from cv_bridge import CvBridge
from sensor_msgs.msg import CompressedImage, Image

from ..common.images import ImageError, decode_compressed
from .image_codec import RateLimiter, compressed_format, encode_jpeg

COMPRESSOR_DEFAULTS = {"max_rate": 0.0, "jpeg_quality": 80}


def parse_compressor_params(private: dict, source: str = "~") -> dict:
    """Validated private parameters of image_compressor (pure)."""
    out = dict(COMPRESSOR_DEFAULTS)
    for key, value in private.items():
        if key not in COMPRESSOR_DEFAULTS:
            raise ValueError(f"{source}{key}: unknown parameter (value {value!r})")
        out[key] = value
    rate, quality = out["max_rate"], out["jpeg_quality"]
    if isinstance(rate, bool) or not isinstance(rate, int | float) or not rate >= 0.0:
        raise ValueError(f"{source}max_rate: must be a number >= 0 Hz (got {rate!r})")
    if isinstance(quality, bool) or not isinstance(quality, int) or not 1 <= quality <= 100:
        raise ValueError(f"{source}jpeg_quality: must be an integer 1..100 (got {quality!r})")
    out["max_rate"] = float(rate)
    return out


def _private_params(keys) -> dict:
    return {k: rospy.get_param("~" + k) for k in keys if rospy.has_param("~" + k)}


def compressor_main():
    rospy.init_node("image_compressor")
    try:
        p = parse_compressor_params(_private_params(COMPRESSOR_DEFAULTS), rospy.get_name() + "/")
    except ValueError as exc:
        rospy.logfatal(str(exc))
        sys.exit(1)
    bridge = CvBridge()
    limiter = RateLimiter(1.0 / p["max_rate"] if p["max_rate"] > 0 else 0.0)
    pub = rospy.Publisher("image/compressed", CompressedImage, queue_size=5)

    def on_image(msg: Image):
        if not limiter.accept(msg.header.stamp.to_sec()):
            return
        try:
            pixels = bridge.imgmsg_to_cv2(msg)
            data = encode_jpeg(pixels, msg.encoding, p["jpeg_quality"])
        except Exception as exc:  # cv_bridge raises its own error types
            rospy.logwarn_throttle(5.0, f"image_compressor: frame skipped: {exc}")
            return
        pub.publish(
            CompressedImage(header=msg.header, format=compressed_format(msg.encoding), data=data)
        )

    rospy.Subscriber("image", Image, on_image, queue_size=2, buff_size=2**24)
    rospy.spin()


def decompressor_main():
    rospy.init_node("image_decompressor")
    bridge = CvBridge()
    pub = rospy.Publisher("image", Image, queue_size=5)

    def on_compressed(msg: CompressedImage):
        try:
            pixels, encoding = decode_compressed(msg.format, bytes(msg.data))
        except ImageError as exc:
            rospy.logwarn_throttle(5.0, f"image_decompressor: frame skipped: {exc}")
            return
        out = bridge.cv2_to_imgmsg(pixels, encoding=encoding)
        out.header = msg.header
        pub.publish(out)

    rospy.Subscriber("image/compressed", CompressedImage, on_compressed, queue_size=5)
    rospy.spin()
