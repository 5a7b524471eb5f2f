"""The ball_detector node's parameters: validated in one place, one line per bad value."""

import pytest

from online_behavior_selection.vision.detector_node import parse_config
from online_behavior_selection.vision.errors import VisionParamError


def test_defaults_and_detector_keys_are_parsed():
    config = parse_config({"histogram_file": "h.npz", "min_fill": 0.5, "lockstep": True})
    assert config.histogram_file == "h.npz" and config.lockstep and config.use_depth
    assert config.detector.min_fill == 0.5
    assert config.detector.radius_ratio_range == (0.5, 1.6)


@pytest.mark.parametrize(
    "private, message",
    [
        ({}, r"^/ball_detector: key 'histogram_file' = '': need the path"),
        ({"histogram_file": "h.npz", "use_depth": "yes"}, r"'use_depth' = 'yes': must be true or"),
        ({"histogram_file": "h.npz", "sync_slop_s": 5}, r"'sync_slop_s' = 5: must be in"),
        ({"histogram_file": "h.npz", "sync_slop_s": 0}, r"'sync_slop_s' = 0: must be in \(0, 1\)"),
        ({"histogram_file": "h.npz", "threshold": 3}, r"'threshold' = 3: unknown key"),
        ({"histogram_file": "h.npz", "kernel_px": 0}, r"'kernel_px' = 0: must be in \[1, inf\]"),
    ],
)
def test_bad_parameters_stop_with_one_line(private, message):
    with pytest.raises(VisionParamError, match=message):
        parse_config(private, "/ball_detector")
