"""Reactive (MAP) selection and the linear baseline's advance rule."""

import numpy as np
import pytest

from online_behavior_selection.supervisor.selectors import (
    LinearSelector,
    ReactiveSelector,
    combined_log_likelihood,
    make_selector,
)

NAN3 = [np.nan] * 3


def test_combined_is_hadamard_product_with_missing_modality_as_one():
    ft = np.log([0.1, 0.2, 0.7])
    vis = np.log([0.5, 0.4, 0.1])
    assert np.allclose(combined_log_likelihood(ft, vis), np.log([0.05, 0.08, 0.07]))
    assert np.allclose(combined_log_likelihood(ft, NAN3), ft)


def test_reactive_follows_map_every_update():
    s = ReactiveSelector(3)
    assert s.select([0.2, 0.7, 0.1], NAN3, NAN3, 0.0) == 1
    assert s.select([0.6, 0.3, 0.1], NAN3, NAN3, 0.002) == 0
    assert s.select([0.1, 0.1, 0.8], NAN3, NAN3, 0.004) == 2


def test_reactive_hysteresis_margin_and_dwell():
    s = ReactiveSelector(2, margin=0.2, min_dwell=0.5)
    assert s.select([0.9, 0.1], NAN3[:2], NAN3[:2], 0.0) == 0
    assert s.select([0.45, 0.55], NAN3[:2], NAN3[:2], 1.0) == 0  # within the margin
    assert s.select([0.2, 0.8], NAN3[:2], NAN3[:2], 1.1) == 1
    assert s.select([0.9, 0.1], NAN3[:2], NAN3[:2], 1.2) == 1  # dwell not over
    assert s.select([0.9, 0.1], NAN3[:2], NAN3[:2], 1.7) == 0


def test_linear_advances_only_to_next_and_never_back():
    s = LinearSelector(3)
    uniform = [1 / 3] * 3
    # state 2 is far more likely, but the linear plan only looks at the next node (1)
    assert s.select(uniform, np.log([0.5, 0.1, 0.4]), NAN3, 0) == 0
    assert s.select(uniform, np.log([0.2, 0.3, 0.5]), NAN3, 1) == 1
    # evidence for node 0 again: the linear plan does not go back
    assert s.select(uniform, np.log([0.9, 0.05, 0.05]), NAN3, 2) == 1
    assert s.select(uniform, np.log([0.1, 0.2, 0.7]), NAN3, 3) == 2
    assert s.select(uniform, np.log([0.9, 0.05, 0.05]), NAN3, 4) == 2  # last node stays


def test_linear_uses_both_modalities():
    s = LinearSelector(2)
    # FT favours node 1, vision favours node 0 more strongly: product says stay
    assert s.select([0.5, 0.5], np.log([0.4, 0.6]), np.log([0.9, 0.1]), 0) == 0
    assert s.select([0.5, 0.5], np.log([0.4, 0.6]), np.log([0.5, 0.5]), 1) == 1


def test_linear_ignores_steps_without_evidence_and_confirmations():
    s = LinearSelector(2, confirmations=2)
    assert s.select([0.5, 0.5], [np.nan] * 2, [np.nan] * 2, 0) == 0
    assert s.select([0.5, 0.5], np.log([0.1, 0.9]), [np.nan] * 2, 1) == 0
    assert s.select([0.5, 0.5], np.log([0.9, 0.1]), [np.nan] * 2, 2) == 0  # streak broken
    assert s.select([0.5, 0.5], np.log([0.1, 0.9]), [np.nan] * 2, 3) == 0
    assert s.select([0.5, 0.5], np.log([0.1, 0.9]), [np.nan] * 2, 4) == 1


def test_linear_confirmations_hold_through_updates_that_cannot_tell_the_nodes_apart():
    """Two states with one FT model (the drawer's free space and pre-grasp) differ only in the
    updates with an image; a bag's 3 Hz colour leaves most 30 Hz updates without one."""
    s = LinearSelector(2, confirmations=3)
    same_ft, no_image = np.log([0.5, 0.5]), [np.nan] * 2
    go_image = np.log([0.2, 0.8])
    for i in range(2):
        assert s.select([0.5, 0.5], same_ft, go_image, 2 * i) == 0
        assert s.select([0.5, 0.5], same_ft, no_image, 2 * i + 1) == 0  # a tie: the run holds
    assert s.select([0.5, 0.5], same_ft, go_image, 4) == 1
    s = LinearSelector(2, confirmations=2)
    assert s.select([0.5, 0.5], same_ft, go_image, 0) == 0
    assert s.select([0.5, 0.5], same_ft, np.log([0.8, 0.2]), 1) == 0  # the run ends
    assert s.select([0.5, 0.5], same_ft, go_image, 2) == 0


def test_make_selector_rejects_unknown_method():
    assert make_selector("linear", 3).name == "linear"
    with pytest.raises(ValueError, match="unknown method"):
        make_selector("random", 3)


def test_linear_window_compares_means_once_per_window_not_single_samples():
    s = LinearSelector(2, window=0.1)
    stay, go = np.log([0.9, 0.1]), np.log([0.3, 0.7])
    # one sample that favours the next node among nine that favour the current one: the mean
    # decides at the window's end (t = 0.1), and it says stay
    stamps = [0.002 * i for i in range(1, 52)]
    for i, t in enumerate(stamps):
        assert s.select([0.5, 0.5], go if i == 3 else stay, [np.nan] * 2, t) == 0
    # a window of evidence for the next node advances, at its end and not before
    for i in range(52, 101):  # up to t = 0.200; the second window closes at 0.202
        assert s.select([0.5, 0.5], go, [np.nan] * 2, 0.002 * i) == 0
    assert s.select([0.5, 0.5], go, [np.nan] * 2, 0.002 * 101) == 1


def test_linear_window_weighs_one_image_like_one_ft_sample():
    s = LinearSelector(2, window=0.1)
    tie = np.log([0.5, 0.5])  # free space and pre-grasp: the same FT model
    t = 0.0
    for i in range(51):
        t = 0.002 * (i + 1)
        vision = np.log([0.2, 0.8]) if i == 20 else [np.nan] * 2  # one image in the window
        selected = s.select([0.5, 0.5], tie, vision, t)
    assert selected == 1  # the image decides once the window closes
    r = LinearSelector(2)  # per update: the image's own update advances at once
    assert r.select([0.5, 0.5], tie, [np.nan] * 2, 0.002) == 0
    assert r.select([0.5, 0.5], tie, np.log([0.2, 0.8]), 0.004) == 1


def test_linear_window_restarts_when_time_goes_back():
    s = LinearSelector(2, window=0.1)
    for i in range(40):
        s.select([0.5, 0.5], np.log([0.3, 0.7]), [np.nan] * 2, 5.0 + 0.002 * i)
    # a bag loop: time jumps back; the window starts anew instead of closing at once
    assert s.select([0.5, 0.5], np.log([0.3, 0.7]), [np.nan] * 2, 0.002) == 0
    with pytest.raises(ValueError, match="window"):
        LinearSelector(2, window=-1.0)
