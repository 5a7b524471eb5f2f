"""The evaluation's figures: disturbance spans read from the scenario, one colour per state,
and the belief figure and confusion figures written from records."""

import pathlib

from online_behavior_selection.evaluation import figures
from online_behavior_selection.evaluation.summary import summarize

ROOT = pathlib.Path(__file__).resolve().parents[3]


def drawer_record(method="reactive", scenario="drawer_strong.yaml"):
    return {
        "record_version": 1,
        "status": "finished",
        "task": "drawer_opening",
        "method": method,
        "condition": "strong",
        "seed": 4,
        # another checkout's path: found by name in this one's config/scenarios
        "scenario": f"/elsewhere/config/scenarios/{scenario}",
        "outcome": {"success": False, "sim_duration_s": 12.0, "controller_switches": 3},
        "timeline": {
            "states": [
                "free_space",
                "pregrasp",
                "front_plate_contact",
                "handle_grasped",
                "drawer_open",
            ],
            "true_phase": [[0.0, "free_space"], [4.0, "pregrasp"], [7.0, "front_plate_contact"]],
            "map_state": [[0.1, "free_space"], [5.0, "pregrasp"], [8.0, "handle_grasped"]],
            "controller": [
                [0.0, "hold", 1],
                [0.1, "ibvs_to_pregrasp", 2],
                [5.0, "approach_front_plate", 3],
                [8.0, "grasp_and_pull", 4],
            ],
            "belief": [[0.1 * k, [0.6, 0.1, 0.1, 0.1, 0.1]] for k in range(1, 120)],
            "disturbances": [
                [2.8, "scenario: t=2.800 s event 0: push_ee"],
                [9.0, "scenario: t=9.000 s event 1: hold_drawer"],
                [10.0, "experimenter: t=10.000 s took ball 2, lifted out, and put it aside"],
            ],
        },
    }


def test_disturbance_spans_take_their_lengths_from_the_scenario_and_short_labels():
    spans = figures.disturbance_spans(drawer_record())
    # config/scenarios/drawer_strong.yaml: a 0.6 s push, the drawer held for 3 s
    assert spans[0][:2] == (2.8, 2.8 + 0.6) and spans[0][2] == "push 0.6 s"
    assert spans[1][:2] == (9.0, 12.0) and spans[1][2] == "drawer held 3 s"
    assert spans[2] == (10.0, 10.0, "ball 2 taken")  # an instant
    unknown = drawer_record(scenario="no_such_scenario.yaml")
    assert figures.disturbance_spans(unknown)[0] == (2.8, 2.8, "push")  # length unknown


def test_the_belief_figure_is_written_for_both_methods(tmp_path):
    for method in ("reactive", "linear"):
        path = figures.plot_belief(drawer_record(method), tmp_path / f"{method}.png")
        assert pathlib.Path(path).stat().st_size > 10_000
    empty = drawer_record()
    empty["timeline"]["belief"] = []
    assert figures.plot_belief(empty, tmp_path / "none.png") is None


def test_every_state_has_its_own_colour():
    states = drawer_record()["timeline"]["states"]
    colours = figures.state_colours(states)
    assert len(set(colours.values())) == len(states)


def test_a_confusion_figure_per_task(tmp_path):
    records = [drawer_record("reactive"), drawer_record("linear")]
    written = figures.plot_confusion_figures(summarize(records), tmp_path)
    assert [pathlib.Path(p).name for p in written] == ["fig_switching_drawer_opening.png"]
    assert pathlib.Path(written[0]).stat().st_size > 10_000
