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


def _belief(**operator):
    from types import SimpleNamespace

    fields = dict(autonomy="full", operator_mode="", operator_state="", operator_source="")
    fields.update(operator)
    return SimpleNamespace(
        task="drawer_opening",
        method="reactive",
        map_state="pregrasp",
        active_controller="approach_front_plate",
        stale_inputs=[],
        **fields,
    )


def test_title_shows_the_operator_mode_and_who_asked():
    from online_behavior_selection.inspection.belief_markers import title_text

    assert title_text(_belief()) == (
        "drawer_opening [reactive]  MAP: pregrasp  ->  approach_front_plate"
    )
    pinned = title_text(
        _belief(operator_mode="pinned", operator_state="pregrasp", operator_source="ann")
    )
    assert pinned.endswith("\nPINNED to pregrasp (by ann)")
    waiting = title_text(
        _belief(autonomy="confirm", operator_mode="waiting", operator_state="drawer_open")
    )
    assert "WAITING for ~confirm of drawer_open" in waiting and "[confirm mode]" in waiting
