import math

from online_behavior_selection.inspection.belief_markers import layout_bars


def test_bars_follow_probabilities_and_mark_map():
    bars = layout_bars(["a", "b", "c"], [0.1, 0.7, 0.2], "b", max_height=0.5)
    assert [b.label for b in bars] == ["a", "b", "c"]
    assert math.isclose(bars[1].height, 0.35)
    assert [b.highlighted for b in bars] == [False, True, False]
    assert bars[0].x < bars[1].x < bars[2].x


def test_bad_probabilities_do_not_break_layout():
    bars = layout_bars(["a", "b"], [float("nan"), 3.0], "a")
    assert bars[0].probability == 0.0 and bars[1].probability == 1.0
    assert all(b.height > 0 for b in bars)
