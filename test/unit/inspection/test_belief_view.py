"""belief_top's lines: bars, the MAP mark, the selection, what the controller runs, switches."""

from online_behavior_selection.inspection.belief_view import BeliefView

STATES = ["free_space", "pregrasp", "front_plate_contact"]


def _view():
    v = BeliefView()
    v.on_belief(
        12.5,
        "drawer_opening",
        "reactive",
        STATES,
        [0.1, 0.7, 0.2],
        "pregrasp",
        "approach_front_plate",
        ["image"],
    )
    return v


def test_waits_for_a_belief():
    assert BeliefView().lines()[-1] == "waiting for /supervisor/belief ..."


def test_a_bar_per_state_proportional_to_its_probability_and_the_map_marked():
    lines = _view().lines(width=60)
    bars = {ln.split()[0].lstrip("*"): ln for ln in lines[1:4]}
    assert set(bars) == set(STATES)
    assert bars["pregrasp"].startswith("*") and not bars["free_space"].startswith("*")
    assert (
        bars["pregrasp"].count("#")
        > bars["front_plate_contact"].count("#")
        > bars["free_space"].count("#")
    )
    assert bars["pregrasp"].endswith("0.700")
    assert all(len(ln) <= 60 for ln in lines)


def test_selection_controller_stale_and_switches():
    v = _view()
    assert "controller: no /controller/state yet" in v.lines()
    v.on_controller_state(12.5, "approach_front_plate", False, "")
    v.on_command(7.0, 3, "free_space", "ibvs_to_pregrasp")
    v.on_command(7.1, 3, "free_space", "ibvs_to_pregrasp")  # the steady repeat: no switch
    v.on_command(9.2, 4, "pregrasp", "approach_front_plate")
    v.on_command(9.9, 5, "", "hold", "stale input: wrench")
    text = "\n".join(v.lines(width=80, now=13.0))
    assert "MAP pregrasp   selected approach_front_plate" in text
    assert "controller: running approach_front_plate" in text
    assert "stale inputs: image   last belief 0.5 s ago" in text
    switches = text.split("last switches:")[1].strip().splitlines()
    assert len(switches) == 3
    assert "#5" in switches[0] and "hold (stale input: wrench)" in switches[0]
    assert "approach_front_plate [pregrasp]" in switches[1]
    v.on_controller_state(13.0, "hold", True, "wrench stale (0.102 s old)")
    assert "controller: HOLD (wrench stale (0.102 s old))" in v.lines()


def test_operator_line_shows_pinned_paused_waiting_and_who_asked():
    v = _view()
    assert "operator: none   autonomy full" in v.lines()
    v.on_operator("full", "pinned", "pregrasp", "alice")
    assert "operator: PINNED to pregrasp (by alice)   autonomy full" in v.lines()
    v.on_operator("confirm", "waiting", "front_plate_contact", "supervisor")
    text = "\n".join(v.lines())
    assert "WAITING for ~confirm of front_plate_contact" in text and "autonomy confirm" in text
    v.on_operator("confirm", "paused", "", "confirm timeout (30 s for pregrasp)")
    assert "operator: PAUSED (by confirm timeout (30 s for pregrasp))" in "\n".join(v.lines())
