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


def test_make_selector_rejects_unknown_method():
    assert make_selector("linear", 3).name == "linear"
    with pytest.raises(ValueError, match="unknown method"):
        make_selector("random", 3)
