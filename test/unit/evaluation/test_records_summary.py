"""Trial records (atomic, resumable) and the summary/figures of the experiment."""

import json

from record_fakes import fake_record

from online_behavior_selection.evaluation.evaluate import pending_trials
from online_behavior_selection.evaluation.monitor import EpisodeLimits, EpisodeMonitor
from online_behavior_selection.evaluation.records import (
    atomic_write_json,
    load_records,
    read_record,
    trial_path,
)
from online_behavior_selection.evaluation.summary import markdown_table, summarize, write_summary


def record(task, method, condition, seed, success, balls=0):
    outcome = {"success": success, "sim_duration_s": 10.0 + seed}
    if task == "ball_grasping":
        outcome.update(balls_removed=balls, balls_total=3)
    return fake_record(task, method, condition, seed, outcome)


def test_atomic_write_leaves_no_partial_file(tmp_path, monkeypatch):
    path = tmp_path / "a" / "r.json"
    atomic_write_json(path, {"x": 1})
    assert json.loads(path.read_text()) == {"x": 1}
    assert path.stat().st_mode & 0o777 == 0o644  # readable like any file, not mkstemp's 0600

    class InjectedError(RuntimeError):
        pass

    import os

    real_replace = os.replace

    def failing_replace(a, b):
        raise InjectedError()

    monkeypatch.setattr(os, "replace", failing_replace)
    try:
        atomic_write_json(path, {"x": 2})
    except InjectedError:
        pass
    monkeypatch.setattr(os, "replace", real_replace)
    assert json.loads(path.read_text()) == {"x": 1}  # old content intact
    assert [p.name for p in path.parent.iterdir()] == ["r.json"]  # no temp left


def test_truncated_or_foreign_records_are_not_counted(tmp_path):
    p = trial_path(tmp_path, "drawer_opening", "reactive", "none", 1)
    p.parent.mkdir(parents=True)
    p.write_text('{"record_version": 1, "status": "fini')
    assert read_record(p) is None
    atomic_write_json(p, record("drawer_opening", "reactive", "none", 1, True))
    assert read_record(p)["seed"] == 1
    assert len(load_records(tmp_path)) == 1


def test_resumed_run_skips_finished_trials_and_interleaves_the_cells(tmp_path):
    cells = (["drawer_opening"], ["reactive", "linear"], ["none", "strong"])
    todo, done = pending_trials(tmp_path, *cells, trials=3, first_seed=5)
    assert done == 0 and len(todo) == 12
    # seed-major: the first four trials cover every cell once
    assert {(m, c) for _, m, c, _ in todo[:4]} == {
        ("reactive", "none"),
        ("reactive", "strong"),
        ("linear", "none"),
        ("linear", "strong"),
    }
    assert [s for *_, s in todo] == [5] * 4 + [6] * 4 + [7] * 4
    for task, method, cond, seed in todo[:5]:  # "interrupted" after five trials
        p = trial_path(tmp_path, task, method, cond, seed)
        p.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_json(p, record(task, method, cond, seed, True))
    again, done = pending_trials(tmp_path, *cells, trials=3, first_seed=5)
    assert done == 5 and again == todo[5:]


def test_summary_counts_and_grasp_fractions(tmp_path):
    recs = [
        record("drawer_opening", "reactive", "light", 1, True),
        record("drawer_opening", "reactive", "light", 2, True),
        record("drawer_opening", "linear", "light", 1, False),
        record("ball_grasping", "reactive", "none", 1, True, balls=3),
        record("ball_grasping", "reactive", "none", 2, True, balls=1),
        record("ball_grasping", "reactive", "none", 3, False, balls=0),
    ]
    entries = {(e["task"], e["method"], e["condition"]): e for e in summarize(recs)}
    assert entries[("drawer_opening", "reactive", "light")]["successes"] == 2
    assert entries[("drawer_opening", "linear", "light")]["success_rate"] == 0.0
    g = entries[("ball_grasping", "reactive", "none")]
    assert g["balls_removed_fraction"] == 4 / 9
    assert g["at_least_one_fraction"] == 2 / 3
    table = markdown_table(summarize(recs))
    assert "| drawer_opening | linear | light | 1 | 0 | 0 % (0–79) |" in table and "0/10" in table
    for r in recs:
        atomic_write_json(
            trial_path(tmp_path, r["task"], r["method"], r["condition"], r["seed"]), r
        )
    write_summary(load_records(tmp_path), tmp_path)
    assert (tmp_path / "fig6_drawer_success.png").stat().st_size > 1000
    assert (tmp_path / "fig7_grasping_success.png").stat().st_size > 1000
    assert json.loads((tmp_path / "summary.json").read_text())["cells"][0]["trials"] >= 1


def test_monitor_drawer_success_and_timeout():
    m = EpisodeMonitor("drawer_opening", EpisodeLimits(sim_timeout_s=60, drawer_travel_m=0.3))
    m.on_belief(0.0, ["a", "b"], [0.9, 0.1], "a")
    m.on_belief(0.01, ["a", "b"], [0.8, 0.2], "a")
    m.on_belief(1.0, ["a", "b"], [0.2, 0.8], "b")
    assert m.map_timeline == [[0.0, "a"], [1.0, "b"]]
    m.on_drawer_opening(5.0, 0.26)
    assert not m.success()
    m.on_drawer_opening(6.0, 0.271)
    assert m.success() and not m.finished()
    m.on_drawer_opening(7.1, 0.2)  # closing again afterwards does not undo the success
    assert m.finished() and m.outcome()["success"]
    t = EpisodeMonitor("ball_grasping", EpisodeLimits(sim_timeout_s=30))
    t.on_balls_removed(0.0, 0)
    t.on_balls_removed(31.0, 1)
    assert t.finished() and t.outcome()["success"] and t.outcome()["balls_removed"] == 1


def test_monitor_counts_distinct_balls_ever_removed():
    m = EpisodeMonitor("ball_grasping", EpisodeLimits(sim_timeout_s=100))
    m.on_balls_removed_ids(1.0, [])
    assert not m.success()
    m.on_balls_removed_ids(2.0, [2])  # lifted out ...
    m.on_balls_removed_ids(3.0, [])  # ... and dropped back: still removed once
    m.on_balls_removed_ids(4.0, [2])  # the same ball again is not a second one
    assert m.success() and m.outcome()["balls_removed"] == 1
    m.on_balls_removed_ids(5.0, [0])
    assert m.outcome()["balls_removed"] == 2 and m.outcome()["removed_ball_ids"] == [0, 2]
    assert m.success_t is None  # all three are needed to end early


def test_a_record_names_the_tree_that_wrote_it_and_whether_it_was_modified(tmp_path):
    import subprocess

    from online_behavior_selection.evaluation.episode import source_revision

    assert source_revision(tmp_path) is None  # not a checkout: says nothing rather than guess
    git = ["git", "-C", str(tmp_path), "-c", "user.name=t", "-c", "user.email=t@t"]
    subprocess.run(git[:3] + ["init", "-q"], check=True)
    (tmp_path / "task.yaml").write_text("a: 1\n")
    subprocess.run(git + ["add", "task.yaml"], check=True)
    subprocess.run(git + ["commit", "-qm", "one"], check=True)
    head = subprocess.run(
        git[:3] + ["rev-parse", "HEAD"], capture_output=True, text=True, check=True
    ).stdout.strip()
    assert source_revision(tmp_path) == head
    (tmp_path / "task.yaml").write_text("a: 2\n")
    assert source_revision(tmp_path) == head + "-dirty"


def test_the_summary_splits_safety_entries_by_whether_a_disturbance_just_began():
    pushed = record("drawer_opening", "reactive", "light", 1, True)
    pushed["outcome"]["success_time_s"] = 20.0
    pushed["safety_violations"] = 3
    pushed["safety_violations_by_kind"] = {"tool_speed": 2, "joint_limit": 1, "workspace": 0}
    # a push at 10 s: the entries 0.5 s and 2.0 s after it are the push's, the one at 15 s not
    pushed["timeline"] = {"disturbances": [[10.0, "scenario: push_ee"]]}
    pushed["safety_events"] = [[10.5, "tool_speed"], [12.0, "tool_speed"], [15.0, "joint_limit"]]
    quiet = record("drawer_opening", "reactive", "light", 2, True)
    quiet["outcome"]["success_time_s"] = 30.0
    failed = record("drawer_opening", "reactive", "light", 3, False)
    (cell,) = summarize([pushed, quiet, failed])
    assert cell["safety_violations"] == 3
    assert cell["safety_violations_by_kind"] == {"joint_limit": 1, "tool_speed": 2}
    assert (cell["safety_after_disturbance"], cell["safety_otherwise"]) == (2, 1)
    assert cell["median_success_time_s"] == 25.0  # the failed trial has no time to count
    row = markdown_table([cell]).splitlines()[2]
    assert "25.0 s" in row and "2 within 2 s after a disturbance" in row


def test_a_run_is_not_resumed_on_another_tree_unless_asked(tmp_path, monkeypatch):
    import pytest

    from online_behavior_selection.evaluation import evaluate

    rec = record("drawer_opening", "reactive", "none", 1, True)
    rec["source_revision"] = "aaaa"
    atomic_write_json(trial_path(tmp_path, "drawer_opening", "reactive", "none", 1), rec)
    assert evaluate.other_revisions([rec], "aaaa") == {}
    assert evaluate.other_revisions([rec], None) == {}  # this tree unknown: nothing to compare
    assert evaluate.other_revisions([rec, {"status": "finished"}], "bbbb") == {
        "aaaa": 1,
        "unknown": 1,
    }
    monkeypatch.setattr(evaluate, "source_revision", lambda: "bbbb")
    args = ["--task", "drawer_opening", "--method", "reactive", "--condition", "none"]
    with pytest.raises(SystemExit, match=r"--out .*1 by aaaa.*this tree is bbbb"):
        evaluate.main(args + ["--trials", "2", "--out", str(tmp_path)])
    # nothing left to run: the summary of the records present is written, whoever wrote them
    assert evaluate.main(args + ["--trials", "1", "--out", str(tmp_path)]) == 0
    assert (tmp_path / "summary.json").is_file()


def test_the_summary_counts_trials_in_which_lockstep_gave_up():
    held = record("drawer_opening", "reactive", "none", 1, True)
    held["lockstep_counts"] = {
        "lockstep_timeouts": 0,
        "frame_ack_timeouts": 0,
        "command_resyncs": 1,
    }
    timed_out = record("drawer_opening", "reactive", "none", 2, True)
    timed_out["lockstep_counts"] = {"lockstep_timeouts": 0, "frame_ack_timeouts": 2}
    realtime = record("drawer_opening", "reactive", "none", 3, True)
    realtime["lockstep_counts"] = None  # not in lockstep: no counts
    old = record("drawer_opening", "reactive", "light", 1, True)  # before lockstep_counts
    entries = {e["condition"]: e for e in summarize([held, timed_out, realtime, old])}
    assert entries["none"]["lockstep_give_ups"] == 1  # the start-up resync is not a give-up
    assert entries["light"]["lockstep_give_ups"] is None


def test_the_summary_counts_drawers_opened_without_the_handle_truly_grasped():
    def drawer(seed, success, phases):
        r = record("drawer_opening", "reactive", "light", seed, success)
        r["timeline"] = {"true_phase": [[float(k), p] for k, p in enumerate(phases)]}
        return r

    grasped = drawer(
        1, True, ["free_space", "front_plate_contact", "handle_grasped", "drawer_open"]
    )
    hooked = drawer(2, True, ["free_space", "front_plate_contact", "drawer_open"])
    failed = drawer(3, False, ["free_space", "front_plate_contact"])  # not a success: not counted
    (cell,) = summarize([grasped, hooked, failed])
    assert cell["opened_without_true_grasp"] == 1
    assert "| 2 (1 without the handle grasped) | 67 % (21–94) |" in markdown_table([cell])
    del hooked["timeline"]  # a record without the true phases: the count is unknown, not 0
    (cell,) = summarize([grasped, hooked])
    assert cell["opened_without_true_grasp"] is None
    assert "| 2 | 100 % (34–100) |" in markdown_table([cell])


def test_the_summary_counts_changes_of_the_map_state():
    def drawer(seed, map_times):
        r = record("drawer_opening", "reactive", "strong", seed, True)
        states = ["free_space", "pregrasp"]
        r["timeline"] = {"map_state": [[t, states[k % 2]] for k, t in enumerate(map_times)]}
        return r

    steady = drawer(1, [0.1, 5.5, 8.0])  # the initial MAP, then 2 changes in separate seconds
    flicker = drawer(2, [0.1, 8.05, 8.1, 8.2, 8.9, 9.0])  # 4 changes within second 8
    (cell,) = summarize([steady, flicker])
    assert cell["median_map_changes"] == 3.5
    assert cell["peak_map_changes_per_s"] == 4
    assert "| 3.5 (4 in 1 s) |" in markdown_table([cell])
    del flicker["timeline"]  # a record without the MAP timeline: unknown, not 0
    (cell,) = summarize([steady, flicker])
    assert cell["median_map_changes"] is None
    assert markdown_table([cell]).rstrip().endswith("| – |")
