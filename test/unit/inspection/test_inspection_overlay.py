import numpy as np

from online_behavior_selection.inspection.overlay import (
    BALL_RGB,
    BallBlob,
    draw_overlay,
    status_lines,
)


def _grey():
    return np.full((120, 160, 3), 128, np.uint8)


def test_ball_circle_in_magenta_at_its_place_and_input_untouched():
    img = _grey()
    out = draw_overlay(img, [BallBlob(80, 60, 20, 0.9)])
    assert (img == 128).all()
    ring = out[60, 100]  # on the circle, right of the centre
    assert tuple(ring) == BALL_RGB
    assert (out[5:15, 5:15] == 128).all()  # far from it nothing changed


def test_bgr_images_get_the_same_colour():
    out = draw_overlay(_grey(), [BallBlob(80, 60, 20, 0.9)], is_rgb=False)
    assert tuple(out[60, 100]) == BALL_RGB[::-1]


def test_non_finite_detections_are_skipped():
    out = draw_overlay(_grey(), [BallBlob(float("nan"), 60, 20, 0.5)])
    assert (out == 128).all()


def test_text_band_darkens_the_top_and_feature_pairs_are_drawn():
    out = draw_overlay(_grey(), (), [((30, 90), (60, 100))], status_lines("top_down", 0.66, "x"))
    assert out[2, 150].max() < 128  # the band
    assert out[90, 30].any() and tuple(out[90, 30]) != (128, 128, 128)


def test_status_lines_only_what_is_known():
    assert status_lines() == []
    assert status_lines("a", 0.5, "c", "IBVS c err 3") == [
        "MAP a p=0.50",
        "selected c",
        "IBVS c err 3",
    ]
