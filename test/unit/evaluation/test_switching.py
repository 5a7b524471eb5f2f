"""Switching against the true phase (evaluation/switching.py) on timelines small enough to
work out by hand, the names of the true phases against the task files, and every committed
records set summarised with the intervals and the switching figures."""

import ast
import json
import math
import pathlib

import pytest

from online_behavior_selection.evaluation import switching
from online_behavior_selection.evaluation.records import load_records
from online_behavior_selection.evaluation.summary import markdown_report, summarize
from online_behavior_selection.supervisor.task_spec import load_task

ROOT = pathlib.Path(__file__).resolve().parents[3]
DRAWER_CONTROLLERS = {
    "ibvs_to_pregrasp": "free_space",
    "approach_front_plate": "pregrasp",
    "slide_down_to_handle": "front_plate_contact",
    "grasp_and_pull": "handle_grasped",
    "release_and_retreat": "drawer_open",
}
STATES = list(DRAWER_CONTROLLERS.values())


def drawer_record(method, truth, map_state, controller=None, duration=6.0, seed=1):
    return {
        "record_version": 1,
        "status": "finished",
        "task": "drawer_opening",
        "method": method,
        "condition": "none",
        "seed": seed,
        "outcome": {"success": True, "sim_duration_s": duration, "controller_switches": 7},
        "timeline": {
            "states": STATES,
            "true_phase": truth,
            "map_state": map_state,
            "controller": controller or [[0.0, "hold", 1]],
        },
    }


# true phase: free space 0-2 s, pregrasp 2-5 s, front-plate contact 5 s to the end
TRUTH = [[0.0, "free_space"], [2.0, "pregrasp"], [5.0, "front_plate_contact"]]
# MAP: unknown before 1 s, then free space, pregrasp, a short contact between two true changes
MAP = [[1.0, "free_space"], [3.0, "pregrasp"], [4.0, "front_plate_contact"], [4.5, "pregrasp"]]


def test_agreement_over_the_known_span_with_a_map_change_between_true_changes():
    t = switching.trial_switching(drawer_record("reactive", TRUTH, MAP), DRAWER_CONTROLLERS)
    # known 1-6 s (5 s); equal: free space 1-2, pregrasp 3-4 and 4.5-5 -> 2.5 s of 5
    assert t["agreement"] == pytest.approx(0.5)
    assert t["known_s"] == pytest.approx(5.0)
    assert t["confusion_s"] == {
        "free_space": {"free_space": pytest.approx(1.0)},
        "pregrasp": {
            "free_space": pytest.approx(1.0),
            "pregrasp": pytest.approx(1.5),
            "front_plate_contact": pytest.approx(0.5),
        },
        "front_plate_contact": {"pregrasp": pytest.approx(1.0)},
    }
    assert (t["map_changes"], t["true_phase_changes"], t["decision_changes"]) == (3, 2, 3)
    assert t["controller_switches"] == 7  # the outcome's count, as recorded


def test_the_last_values_hold_until_the_end_of_the_trial():
    # 8 s instead of 6: the last pair (true contact, MAP pregrasp) lasts 3 s, not 1
    t = switching.trial_switching(
        drawer_record("reactive", TRUTH, MAP, duration=8.0), DRAWER_CONTROLLERS
    )
    assert t["agreement"] == pytest.approx(2.5 / 7.0)
    # a change stamped after the end does not count time
    late = drawer_record("reactive", TRUTH + [[9.0, "handle_grasped"]], MAP, duration=8.0)
    assert switching.trial_switching(late, DRAWER_CONTROLLERS)["agreement"] == pytest.approx(
        2.5 / 7.0
    )


def test_the_linear_node_is_the_commanded_controllers_state_and_a_hold_keeps_it():
    controller = [
        [0.0, "hold", 1],  # taring: no node yet (unknown prefix 0-0.5 s)
        [0.5, "ibvs_to_pregrasp", 3],
        [2.5, "approach_front_plate", 4],
        [3.5, "hold", 5],  # stale input: the node is still pregrasp
        [4.0, "slide_down_to_handle", 6],
    ]
    # the filter's MAP says free space throughout; the linear selector does not use it
    rec = drawer_record("linear", TRUTH, [[0.1, "free_space"]], controller)
    t = switching.trial_switching(rec, DRAWER_CONTROLLERS)
    # known 0.5-6 s; equal: free space 0.5-2, pregrasp 2.5-4, contact 5-6 -> 4 s of 5.5
    assert t["agreement"] == pytest.approx(4.0 / 5.5)
    assert t["confusion_s"]["pregrasp"] == {
        "free_space": pytest.approx(0.5),
        "pregrasp": pytest.approx(1.5),
        "front_plate_contact": pytest.approx(1.0),
    }
    assert t["decision_changes"] == 2 and t["map_changes"] == 0
    # filter MAP against the truth, 0.1-6 s: free space 0.1-2 of 5.9
    assert t["map_agreement"] == pytest.approx(1.9 / 5.9)
    # a controller the task file does not name is unknown time, not a disagreement
    renamed = [row[:] for row in controller]
    renamed[4][1] = "some_other_controller"
    t = switching.trial_switching(drawer_record("linear", TRUTH, MAP, renamed), DRAWER_CONTROLLERS)
    assert t["known_s"] == pytest.approx(3.5) and t["agreement"] == pytest.approx(3.0 / 3.5)


def test_a_different_naming_of_the_true_phases_is_mapped_by_the_dict():
    sim_names = {"far": "free_space", "near": "pregrasp", "touch": "front_plate_contact"}
    truth = [[t, {v: k for k, v in sim_names.items()}[p]] for t, p in TRUTH]
    rec = drawer_record("reactive", truth, MAP)
    assert switching.trial_switching(rec, DRAWER_CONTROLLERS)["agreement"] == 0.0  # unmapped
    mapped = switching.trial_switching(rec, DRAWER_CONTROLLERS, phase_to_state=sim_names)
    assert mapped["agreement"] == pytest.approx(0.5)


# the drawer's last phases: the truth's drawer_open from 0.20 m (at 3 s), the task's success
# (0.27 m) at 4 s; the fingers' links on the bar chatter in between (contact at 2.5-2.7 s)
PULL_TRUTH = [
    [0.0, "front_plate_contact"],
    [1.0, "handle_grasped"],
    [2.5, "front_plate_contact"],
    [2.7, "handle_grasped"],
    [3.0, "drawer_open"],
]


def pull_record(success_time):
    rec = drawer_record("reactive", PULL_TRUTH, [[0.0, "front_plate_contact"]], duration=5.0)
    rec["timeline"]["map_state"] = [[0.0, "front_plate_contact"], [1.0, "handle_grasped"]]
    rec["outcome"]["success"] = success_time is not None
    rec["outcome"]["success_time_s"] = success_time
    return rec


def test_the_truth_is_moved_to_the_drawer_tasks_moments():
    rec = pull_record(4.0)
    assert switching.true_states(rec) == [
        [0.0, "front_plate_contact"],
        [1.0, "handle_grasped"],  # the contact chatter while holding the bar, and the pull
        [4.0, "drawer_open"],  # from 0.20 m: the success opening
    ]
    t = switching.trial_switching(rec, DRAWER_CONTROLLERS)
    assert t["agreement"] == pytest.approx(4.0 / 5.0)  # MAP handle_grasped past the success
    assert t["phase_agreement"] == pytest.approx(2.8 / 5.0)  # by name: 0-1, 1-2.5, 2.7-3
    assert t["true_phase_changes"] == 2
    by_name = switching.true_states(rec, moments={})
    assert [s for _t, s in by_name] == [s for _t, s in PULL_TRUTH]


def test_a_drawer_that_never_reaches_the_success_opening_is_never_open():
    rec = pull_record(None)
    assert switching.true_states(rec)[-1] == [1.0, "handle_grasped"]
    assert switching.trial_switching(rec, DRAWER_CONTROLLERS)["agreement"] == pytest.approx(1.0)


def test_a_contact_after_letting_go_is_contact_again():
    truth = [*PULL_TRUTH[:2], [2.0, "free_space"], [2.5, "front_plate_contact"]]
    rec = drawer_record("reactive", truth, [[0.0, "free_space"]])
    assert [s for _t, s in switching.true_states(rec)] == [
        "front_plate_contact",
        "handle_grasped",
        "free_space",
        "front_plate_contact",
    ]


def test_a_record_without_the_timelines_has_no_switching_figures():
    rec = drawer_record("reactive", TRUTH, MAP)
    del rec["timeline"]["true_phase"]
    assert switching.trial_switching(rec, DRAWER_CONTROLLERS) is None
    assert switching.cell_switching([rec], DRAWER_CONTROLLERS) is None


def test_a_cell_gives_median_min_max_and_sums_the_confusion_before_normalising():
    one = drawer_record("reactive", TRUTH, MAP, seed=1)  # agreement 0.5
    same = drawer_record("reactive", TRUTH, [[0.0, s] for _t, s in TRUTH[:1]], seed=2)
    # trial 2: MAP free space 0-6: agreement 2/6, 3 s of pregrasp and 1 s of contact as free
    cell = switching.cell_switching([one, same], DRAWER_CONTROLLERS)
    assert cell["trials"] == 2 and cell["decision_state"] == "MAP state"
    assert cell["agreement"]["min"] == pytest.approx(1 / 3)
    assert cell["agreement"]["max"] == pytest.approx(0.5)
    assert cell["agreement"]["median"] == pytest.approx((0.5 + 1 / 3) / 2)
    assert cell["map_changes"] == {"median": 1.5, "min": 0, "max": 3}
    c = cell["confusion"]
    assert c["rows"] == STATES and c["columns"] == STATES
    pregrasp = c["row_fractions"][STATES.index("pregrasp")]
    # pregrasp row summed: free space 1 + 3, pregrasp 1.5, contact 0.5 (of 6 s)
    assert pregrasp[:3] == [pytest.approx(4 / 6, abs=1e-4), 0.25, pytest.approx(0.5 / 6, 1e-3)]
    assert c["row_fractions"][STATES.index("drawer_open")] == [None] * 5  # never true


def _phases_returned(function_name):
    src = (ROOT / "src/online_behavior_selection/simulation/ground_truth.py").read_text()
    (fn,) = [n for n in ast.walk(ast.parse(src)) if getattr(n, "name", None) == function_name]
    return {
        n.value.value
        for n in ast.walk(fn)
        if isinstance(n, ast.Return) and isinstance(n.value, ast.Constant)
    }


@pytest.mark.parametrize(
    "task, function_name", [("drawer_opening", "drawer_phase"), ("ball_grasping", "ball_phase")]
)
def test_every_true_phase_maps_onto_a_state_of_the_task_file(task, function_name):
    mapping = switching.TRUE_PHASE_TO_STATE[task]
    assert set(mapping) == _phases_returned(function_name)
    spec = load_task(ROOT / "config" / "tasks" / f"{task}.yaml")
    assert sorted(mapping.values()) == sorted(spec.state_names)
    states_of = switching.controller_states(task)
    assert sorted(states_of.values()) == sorted(spec.state_names)
    assert switching.HOLD_CONTROLLER not in states_of


def test_wilson_intervals_against_known_values():
    from online_behavior_selection.evaluation.summary import wilson_interval

    assert wilson_interval(0, 20) == [0.0, pytest.approx(0.1611, abs=1e-4)]
    assert wilson_interval(20, 20) == [pytest.approx(0.8389, abs=1e-4), 1.0]
    assert wilson_interval(10, 20) == pytest.approx([0.2993, 0.7007], abs=1e-4)
    assert wilson_interval(1, 10) == pytest.approx([0.0179, 0.4042], abs=1e-4)
    assert wilson_interval(0, 0) is None


def test_the_summary_carries_intervals_and_a_switching_table_per_task():
    recs = [drawer_record("reactive", TRUTH, MAP, seed=s) for s in (1, 2, 3)]
    recs[2]["outcome"]["success"] = False
    (cell,) = summarize(recs, states_of={"drawer_opening": DRAWER_CONTROLLERS})
    assert cell["success_rate_ci95"] == pytest.approx([0.2077, 0.9385], abs=1e-4)
    assert cell["switching"]["agreement"]["median"] == pytest.approx(0.5)
    md = markdown_report([cell])
    assert "| reactive | none | 3 | 50 % (50–50) |" in md
    assert "| pregrasp | 33 % | 50 % | 17 % | · | · | 9.0 |" in md  # 3 trials x 3 s
    assert "Wilson 95 %" in md


def _committed_record_sets():
    runs = (ROOT / "results").glob("*/trials*")  # trials/ or its pack, trials.tar.xz
    return sorted({p.parent for p in runs})


@pytest.mark.parametrize("out", _committed_record_sets(), ids=lambda p: p.name)
def test_every_committed_records_set_summarises_with_its_committed_success_counts(out):
    entries = summarize(load_records(out))
    assert entries
    for e in entries:
        lo, hi = e["success_rate_ci95"]
        assert lo <= e["success_rate"] <= hi
        w = e["switching"]
        assert w is None or 0.0 <= w["agreement"]["min"] <= w["agreement"]["max"] <= 1.0
        assert w is None or all(
            row is None or math.isclose(sum(x for x in row if x is not None), 1.0, abs_tol=1e-3)
            for row in w["confusion"]["row_fractions"]
            if any(x is not None for x in row)
        )
    summary = out / "summary.json"
    if summary.is_file():

        def counts(cells):
            return {
                (c["task"], c["method"], c["condition"]): (c["trials"], c["successes"])
                for c in cells
            }

        assert counts(entries) == counts(json.loads(summary.read_text())["cells"])
