"""Image decoding of Image / CompressedImage-shaped messages, rospy (bytes) and rosbags (numpy)."""

from types import SimpleNamespace

import cv2
import numpy as np
import pytest

from online_behavior_selection.common.images import (
    ImageError,
    decode_compressed,
    image_to_bgr,
    raw_pixels,
)

BGR = np.array([[[10, 20, 30], [40, 50, 60], [70, 80, 90]]] * 2, np.uint8)  # 2 rows x 3 px


def raw(encoding, pixels, pad=0, as_numpy=False):
    h, w = pixels.shape[:2]
    rows = pixels.reshape(h, -1)
    rows = np.hstack([rows, np.full((h, pad), 255, np.uint8)])  # row padding must be ignored
    data = rows.reshape(-1) if as_numpy else rows.tobytes()
    return SimpleNamespace(encoding=encoding, height=h, width=w, step=rows.shape[1], data=data)


@pytest.mark.parametrize("as_numpy", [False, True])
@pytest.mark.parametrize(
    ("encoding", "pixels"),
    [
        ("bgr8", BGR),
        ("rgb8", BGR[:, :, ::-1]),
        ("bgra8", np.dstack([BGR, np.full(BGR.shape[:2], 7, np.uint8)])),
        ("rgba8", np.dstack([BGR[:, :, ::-1], np.full(BGR.shape[:2], 7, np.uint8)])),
    ],
)
def test_raw_colour_encodings_give_the_same_bgr(encoding, pixels, as_numpy):
    image = image_to_bgr(raw(encoding, np.ascontiguousarray(pixels), pad=5, as_numpy=as_numpy))
    np.testing.assert_array_equal(image, BGR)
    assert image.flags["C_CONTIGUOUS"]


def test_mono8_becomes_grey_bgr():
    grey = np.array([[0, 100, 200]], np.uint8)
    image = image_to_bgr(raw("mono8", grey[:, :, None], pad=1))
    np.testing.assert_array_equal(image, np.repeat(grey[:, :, None], 3, axis=2))


def test_the_result_does_not_share_the_message_buffer():
    msg = raw("bgr8", BGR, as_numpy=True)
    image = image_to_bgr(msg)
    msg.data[:] = 0
    np.testing.assert_array_equal(image, BGR)


@pytest.mark.parametrize(
    ("msg", "reason"),
    [
        (
            SimpleNamespace(encoding="32FC1", height=1, width=1, step=4, data=b"\0" * 4),
            "unsupported encoding '32FC1'",
        ),
        (
            SimpleNamespace(encoding="bgr8", height=2, width=3, step=8, data=b"\0" * 16),
            "empty or inconsistent image 3x2 step 8",
        ),
        (
            SimpleNamespace(encoding="bgr8", height=0, width=3, step=9, data=b""),
            "empty or inconsistent image 3x0 step 9",
        ),
        (
            SimpleNamespace(encoding="bgr8", height=2, width=3, step=9, data=b"\0" * 17),
            "image data 17 B shorter than step*height",
        ),
    ],
)
def test_a_bad_raw_image_is_refused_with_its_reason(msg, reason):
    with pytest.raises(ImageError) as err:
        raw_pixels(msg)
    assert str(err.value) == reason


def _jpeg(bgr):
    return cv2.imencode(".png", bgr)[1].tobytes()  # lossless, so pixels compare exactly


@pytest.mark.parametrize("as_numpy", [False, True])
def test_compressed_images_decode_to_bgr(as_numpy):
    data = _jpeg(BGR)
    data = np.frombuffer(data, np.uint8).copy() if as_numpy else data
    for fmt in ("bgr8; jpeg compressed bgr8", "rgb8; jpeg compressed bgr8", "jpg"):
        np.testing.assert_array_equal(image_to_bgr(SimpleNamespace(format=fmt, data=data)), BGR)
    pixels, encoding = decode_compressed("rgb8; jpeg compressed bgr8", data)
    assert encoding == "rgb8"
    np.testing.assert_array_equal(pixels, BGR[:, :, ::-1])
    pixels, encoding = decode_compressed("jpeg", data)  # no encoding named: bgr8
    assert encoding == "bgr8"
    np.testing.assert_array_equal(pixels, BGR)


def test_bad_compressed_images_are_refused():
    with pytest.raises(ImageError, match="undecodable compressed image"):
        image_to_bgr(SimpleNamespace(format="jpeg", data=b"not an image"))
    with pytest.raises(ImageError, match="undecodable image data"):
        decode_compressed("bgr8; jpeg compressed bgr8", b"not an image")
    with pytest.raises(ImageError, match="unsupported compressed image format"):
        decode_compressed("16UC1; compressedDepth png", b"")
