"""compare_records: stamped timelines must match to the letter, receipt-timed ones in payload."""

import copy

from record_fakes import fake_record

from online_behavior_selection.evaluation.compare_records import compare, compare_runs, main
from online_behavior_selection.evaluation.records import atomic_write_json, load_records, trial_path


def _record(seed=1):
    return fake_record(
        "drawer_opening",
        "reactive",
        "none",
        seed,
        outcome={
            "success": True,
            "success_time_s": 20.0,
            "sim_duration_s": 21.0,
            "controller_switches": 2,
            "holds": 1,
        },
        timeline={
            "map_state": [[0.002, "free_space"], [7.1, "pregrasp"]],
            "belief": [[0.002, [0.9, 0.1]], [0.052, [0.8, 0.2]], [10.0, [0.1, 0.9]]],
            "controller_state": [[0.002, True, "taring", "", "taring"]],
            "controller": [[0.01, "hold", 1], [0.3, "ibvs_to_pregrasp", 2]],
            "true_phase": [[0.0, "free_space"], [7.0, "pregrasp"]],
            "disturbances": [],
        },
    )


def test_identical_records_are_the_same():
    r = compare(_record(), _record())
    assert r == {"same": True, "differences": [], "notes": [], "max_receipt_dt_s": 0.0}


def test_receipt_times_may_move_but_payloads_may_not():
    a, b = _record(), _record()
    b["timeline"]["controller"][1][0] = 0.31
    b["outcome"]["success_time_s"] = 20.008
    r = compare(a, b)
    assert r["same"] and r["max_receipt_dt_s"] == 0.01
    b["timeline"]["controller"][1][1] = "approach_front_plate"
    assert not compare(a, b)["same"]


def test_the_start_up_hold_may_be_missed_by_one_judge():
    a, b = _record(), _record()
    del b["timeline"]["controller"][0]  # connected after the latched HOLD was replaced
    b["outcome"]["controller_switches"], b["outcome"]["holds"] = 1, 0
    assert compare(a, b)["same"]


def test_a_stamped_timeline_differing_anywhere_is_a_difference():
    a = _record()
    b = copy.deepcopy(a)
    b["timeline"]["map_state"][1][0] = 7.102
    r = compare(a, b)
    assert not r["same"]
    assert r["differences"] == ["timeline.map_state: 2 vs 2 rows, first differs at 1"]
    c = copy.deepcopy(a)
    c["outcome"]["success"] = False
    assert compare(a, c)["differences"] == ["outcome.success: True vs False"]


def test_runs_compare_trial_by_trial(tmp_path, capsys):
    for run, seeds in (("a", (1, 2)), ("b", (1, 2, 3))):
        for s in seeds:
            rec = _record(s)
            if run == "b" and s == 2:
                rec["timeline"]["belief"][1][1] = [0.7, 0.3]
            atomic_write_json(
                trial_path(tmp_path / run, "drawer_opening", "reactive", "none", s), rec
            )
    result = compare_runs(load_records(tmp_path / "a"), load_records(tmp_path / "b"))
    assert sorted(result) == [
        "drawer_opening / reactive / none / 1",
        "drawer_opening / reactive / none / 2",
    ]
    assert result["drawer_opening / reactive / none / 1"]["same"]
    assert not result["drawer_opening / reactive / none / 2"]["same"]
    assert main([str(tmp_path / "a"), str(tmp_path / "b")]) == 1
    assert "DIFFERENT" in capsys.readouterr().out


def test_the_span_both_cover_and_the_start_up_race():
    a, b = _record(), _record()
    a["timeline"]["belief"].append([12.0, [0.5, 0.5]])  # the judge of a stopped later
    a["timeline"]["map_state"].append([11.0, "front_plate_contact"])
    assert compare(a, b)["same"]  # both cover up to 10 s; a's row at 11 s is past that
    b["timeline"]["map_state"].append([9.0, "front_plate_contact"])
    assert not compare(a, b)["same"]  # within the common span
    c = _record()
    c["timeline"]["controller_state"][0][0] = 0.004  # the HOLD's first tick a tick later
    r = compare(_record(), c)
    assert r["same"]
    assert r["notes"] == ["timeline.controller_state: start-up rows (t < 0.1 s) differ"]
