import math

import pytest

from online_behavior_selection.inspection.replay_score import (
    agreement,
    backward_steps,
    count_changes,
    judge,
    label_at,
    recognition_delays,
    segments,
)

TRUTH = [(0.0, "free"), (2.0, "pre"), (5.0, "contact"), (9.0, "pre")]


def test_label_at_is_a_step_function():
    assert label_at(TRUTH, -1.0) is None
    assert label_at(TRUTH, 0.0) == "free"
    assert label_at(TRUTH, 4.99) == "pre"
    assert label_at(TRUTH, 100.0) == "pre"


def test_segments_merge_repeats_and_stop_at_end():
    assert segments([(0, "a"), (1, "a"), (2, "b")], 3.0) == [(0.0, 2.0, "a"), (2.0, 3.0, "b")]


def test_agreement_is_time_weighted():
    estimate = [(0.0, "free"), (3.0, "pre"), (6.0, "contact"), (10.0, "pre")]
    # disagree on [2,3), [5,6), [9,10) -> 3 of 10 s
    assert math.isclose(agreement(TRUTH, estimate, 0.0, 10.0), 0.7)
    assert agreement(TRUTH, TRUTH, 0.0, 10.0) == 1.0
    assert agreement(TRUTH, [(0.0, "other")], 0.0, 10.0) == 0.0


def test_delays_from_first_long_segment():
    estimate = [(0.0, "free"), (3.5, "pre"), (5.2, "contact")]
    d = recognition_delays(TRUTH, estimate, 10.0)
    assert d["free"] == 0.0 and d["pre"] == 1.5 and math.isclose(d["contact"], 0.2)
    assert math.isinf(recognition_delays(TRUTH, [(0.0, "free")], 10.0)["contact"])


def test_short_true_blips_are_not_required():
    truth = [(0.0, "a"), (1.0, "b"), (1.05, "a"), (3.0, "c")]
    d = recognition_delays(truth, [(0.0, "a"), (3.1, "c")], 5.0, min_duration=0.2)
    assert set(d) == {"a", "c"}


def test_judge_names_each_failure():
    estimate = [(0.0, "free"), (4.0, "pre")]
    v = judge(TRUTH, estimate, 0.0, 10.0, 0.9, 1.0, ["pre", "contact", "gone"])
    assert not v.ok
    text = " ".join(v.failures)
    assert "agreement" in text and "'pre'" in text and "'contact'" in text and "'gone'" in text
    assert judge(TRUTH, TRUTH, 0.0, 10.0, 0.99, 0.0, ["free", "pre", "contact"]).ok


def test_lagged_agreement_forgives_a_trailing_estimate_only():
    truth = [(0.0, "a"), (5.0, "b")]
    late = [(0.0, "a"), (5.3, "b")]
    early = [(0.0, "a"), (4.7, "b")]
    assert math.isclose(agreement(truth, late, 0.0, 10.0), 0.97)
    assert agreement(truth, late, 0.0, 10.0, lag=0.5) == 1.0
    assert math.isclose(agreement(truth, early, 0.0, 10.0, lag=0.5), 0.97, abs_tol=0.002)
    # the grid version equals the exact one without lag
    assert math.isclose(agreement(TRUTH, late, 0.0, 10.0), agreement(TRUTH, late, 0.0, 10.0, 1e-9))


def test_backward_steps_ignore_holds():
    order = ["a", "b", "c"]
    assert backward_steps([(0, "a"), (1, None), (2, "b"), (3, "c")], order) == []
    assert backward_steps([(0, "a"), (1, "c"), (2, None), (3, "b")], order) == [(3, "c", "b")]


def test_judge_takes_a_delay_per_phase():
    estimate = [(0.0, "free"), (3.5, "pre"), (5.2, "contact")]
    assert judge(TRUTH, estimate, 0.0, 10.0, 0.0, 0.0, {"pre": 2.0, "contact": 0.5}).ok
    v = judge(TRUTH, estimate, 0.0, 10.0, 0.0, 0.0, {"pre": 1.0})
    assert v.failures == ["phase 'pre' recognised after 1.50 s > 1.0 s"]


def test_count_changes_totals_and_finds_the_densest_second():
    # a slow start, then a burst of four changes within 0.3 s, repeats not counted
    timeline = [(0.0, "a"), (0.0, "a"), (2.0, "b"), (5.0, "a"), (5.1, "b"), (5.2, "a")]
    timeline += [(5.3, "b"), (5.3, "b"), (8.0, "c")]
    c = count_changes(timeline, 0.0, 10.0)
    assert (c.total, c.max_in_window, c.window_start) == (6, 4, 5.0)
    assert math.isclose(c.per_s, 0.6)
    # the window is half-open: changes exactly window s apart are not in the same one
    spaced = count_changes([(0.0, "a"), (1.0, "b"), (2.0, "a"), (3.0, "b")], 0.0, 4.0)
    assert (spaced.total, spaced.max_in_window) == (3, 1)
    assert count_changes([(0.0, "a"), (1.0, "b"), (1.9, "a")], 0.0, 4.0).max_in_window == 2


def test_count_changes_only_inside_the_span():
    timeline = [(0.0, "a"), (0.5, "b"), (3.0, "a"), (12.0, "b")]
    c = count_changes(timeline, 1.0, 10.0)
    assert (c.total, c.max_in_window, c.window_start) == (1, 1, 3.0)
    none = count_changes([(0.0, "a")], 0.0, 5.0)
    assert (none.total, none.max_in_window) == (0, 0) and math.isnan(none.window_start)


def test_count_changes_refuses_an_empty_span():
    with pytest.raises(ValueError, match="end > start"):
        count_changes([(0.0, "a")], 2.0, 2.0)


def test_count_changes_in_the_order_given_not_by_stamp():
    # a repeat of the last label stamped ahead of the next samples (the supervisor's stale-input
    # repeat) is no change; sorting by stamp would have made two
    arrived = [(0.0, "a"), (1.0, "b"), (1.5, "b"), (1.2, "b"), (1.3, "c"), (1.29, "a")]
    c = count_changes(arrived, 0.0, 5.0)
    assert (c.total, c.max_in_window, c.window_start) == (3, 3, 1.0)
    by_stamp = sorted(arrived)
    assert count_changes(by_stamp, 0.0, 5.0).total == 4
