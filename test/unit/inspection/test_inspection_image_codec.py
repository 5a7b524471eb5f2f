import numpy as np
import pytest

from online_behavior_selection.common.images import ImageError, decode_compressed
from online_behavior_selection.inspection.image_codec import (
    RateLimiter,
    compressed_format,
    encode_jpeg,
)
from online_behavior_selection.inspection.image_codec_node import parse_compressor_params


def _picture():
    img = np.zeros((48, 64, 3), np.uint8)
    img[:, :32] = (255, 0, 0)  # red left half in rgb8
    img[:, 32:] = (0, 0, 255)
    return img


def test_rgb_round_trip_keeps_channel_order():
    data = encode_jpeg(_picture(), "rgb8", 90)
    pixels, enc = decode_compressed(compressed_format("rgb8"), data)
    assert enc == "rgb8" and pixels.shape == (48, 64, 3)
    assert pixels[24, 5, 0] > 200 and pixels[24, 5, 2] < 60  # still red on the left
    assert pixels[24, 60, 2] > 200 and pixels[24, 60, 0] < 60


def test_format_string_is_image_transports():
    assert compressed_format("rgb8") == "rgb8; jpeg compressed bgr8"
    assert compressed_format("mono8") == "mono8; jpeg compressed mono8"


def test_bad_input_is_refused():
    with pytest.raises(ImageError):
        encode_jpeg(np.zeros((4, 4), np.uint16), "16UC1", 80)
    with pytest.raises(ImageError):
        decode_compressed("rgb8; jpeg compressed bgr8", b"not a jpeg")
    with pytest.raises(ImageError):
        decode_compressed("16UC1; compressedDepth png", b"")


def test_rate_limiter_thins_and_restarts_on_earlier_stamps():
    lim = RateLimiter(0.25)
    kept = [t for t in np.arange(0.0, 1.0, 1 / 30) if lim.accept(float(t))]
    assert len(kept) == 4
    assert lim.accept(0.0)  # a bag played again
    assert all(RateLimiter(0.0).accept(t) for t in (0.0, 0.0, 0.001))


@pytest.mark.parametrize(
    "params, key",
    [
        ({"max_rate": -1.0}, "max_rate"),
        ({"jpeg_quality": 0}, "jpeg_quality"),
        ({"rate": 2}, "rate"),
    ],
)
def test_compressor_params_name_key_and_value(params, key):
    with pytest.raises(ValueError, match=f"~{key}"):
        parse_compressor_params(params)
    assert parse_compressor_params({"max_rate": 4, "jpeg_quality": 70})["max_rate"] == 4.0
