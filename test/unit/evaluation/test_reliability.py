"""Fault analysis of trial records (evaluation/reliability.py), the monitor's fault timelines and
the scenario's process-fault actions."""

import pytest

from online_behavior_selection.common.config_check import ConfigError
from online_behavior_selection.evaluation.monitor import EpisodeLimits, EpisodeMonitor
from online_behavior_selection.evaluation.records import (
    RECORD_VERSION,
    atomic_write_json,
    trial_path,
)
from online_behavior_selection.evaluation.reliability import (
    BASELINE,
    BASELINE_SCENARIO,
    FAULT_DIR,
    FAULTS,
    TASK,
    analyse,
    main,
    pending_trials,
    table,
)
from online_behavior_selection.simulation.scenario import launch_requirements, load_scenario

PARAMS = {"rate": 500.0, "wrench_timeout": 0.1, "image_timeout": 0.5, "joint_state_timeout": 0.05}


def record(monitor, fault_t, action, success=True):
    monitor.on_disturbance(fault_t + 0.002, f"scenario: t={fault_t:.3f} s event 0: {action}")
    return {
        "status": "finished",
        "seed": 3,
        "outcome": {"success": success},
        "safety_violations": 0,
        "timeline": monitor.timelines(),
    }


def test_hold_latency_reason_stale_inputs_and_resumption():
    m = EpisodeMonitor("drawer_opening", EpisodeLimits(sim_timeout_s=60))
    m.on_controller_state(3.0, False, "", "ibvs_to_pregrasp")
    m.on_controller_state(4.104, True, "wrench stale (0.102 s old)", "ibvs_to_pregrasp")
    m.on_controller_state(4.106, True, "wrench stale (0.104 s old)", "ibvs_to_pregrasp")  # same
    m.on_stale_inputs(4.2, ["wrench"])
    m.on_controller_state(4.6, False, "", "ibvs_to_pregrasp")
    rows = m.timelines()["controller_state"]
    assert [r[1] for r in rows] == [False, True, False]  # changes only
    out = analyse(record(m, 4.002, "silence_topic"), FAULTS["ft_silent"], PARAMS)
    assert out["hold_latency_s"] == pytest.approx(0.102)
    assert out["allowed_s"] == pytest.approx(0.104) and out["within_requirement"]
    assert out["hold_reason"] == "wrench stale"
    assert out["input_age_at_hold_s"] == pytest.approx(0.102)
    assert out["belief_stale_inputs"] == ["wrench"]
    assert out["resumed_after_s"] == pytest.approx(0.598, abs=1e-3)


def test_a_late_hold_fails_the_requirement_and_a_missing_one_is_noted():
    m = EpisodeMonitor("drawer_opening", EpisodeLimits(sim_timeout_s=60))
    m.on_controller_state(4.2, True, "wrench stale (0.2 s old)", "x")
    out = analyse(record(m, 4.0, "kill_node"), FAULTS["supervisor_killed"], PARAMS)
    assert out["within_requirement"] is False
    m = EpisodeMonitor("drawer_opening", EpisodeLimits(sim_timeout_s=60))
    m.on_controller_state(4.2, True, "no command yet", "x")
    out = analyse(record(m, 4.0, "kill_node"), FAULTS["supervisor_killed"], PARAMS)
    assert "hold_latency_s" not in out and "no" in out["note"]
    assert out["hold_reason"] == "no command yet"


def test_stopped_command_stream_is_found_from_the_exact_tick_stamps():
    m = EpisodeMonitor("drawer_opening", EpisodeLimits(sim_timeout_s=60))
    for k in range(1, 2005):  # ticks every 2 ms up to 4.008 s, then none until 5.0 s
        m.on_controller_tick(k * 0.002)
    for k in range(2500, 2600):
        m.on_controller_tick(k * 0.002)
    ticks = m.timelines()["controller_ticks"]
    assert [r[1] for r in ticks] == ["ticking", "stopped", "ticking"]
    out = analyse(record(m, 4.002, "unload_nodelet"), FAULTS["nodelet_unloaded"], PARAMS)
    assert out["hold_latency_s"] == pytest.approx(0.006)
    assert not out["within_requirement"]  # 6 ms > 2 periods after a 0 s timeout
    assert "nodelet_unloaded | 1 |" in table([out])
    # measured from when the injection completed (the unload service returned) instead
    rec = record(m, 4.002, "unload_nodelet")
    rec["timeline"]["disturbances"].append([4.01, "fault: t=4.007 s unloaded /controller"])
    out = analyse(rec, FAULTS["nodelet_unloaded"], PARAMS)
    assert out["last_command_after_done_s"] == pytest.approx(0.001) and out["within_requirement"]


def test_unfinished_or_faultless_records_are_reported_not_dropped():
    out = analyse({"status": "error", "error": "boom", "seed": 1}, FAULTS["ft_silent"], PARAMS)
    assert out["note"] == "boom" and out["success"] is False
    m = EpisodeMonitor("drawer_opening", EpisodeLimits(sim_timeout_s=60))
    rec = record(m, 4.0, "occlude_camera")
    assert analyse(rec, FAULTS["ft_silent"], PARAMS)["note"] == "the fault never fired"


def test_process_fault_actions_validate_names_and_need_a_restartable_graph(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text(
        "task: any\nevents:\n  - when: {time: 1.0}\n    do: {kill_node: {node: /supervisor}}\n"
    )
    assert launch_requirements(load_scenario(path)) == {"restartable": "true"}
    path.write_text(
        "task: any\nevents:\n  - when: {time: 1.0}\n    do: {ft_bias: {wrench: [0,0,0,0,0,0]}}\n"
    )
    assert launch_requirements(load_scenario(path)) == {}
    path.write_text(
        "task: any\nevents:\n  - when: {time: 1.0}\n"
        "    do: {unload_nodelet: {manager: nodelet_manager, nodelet: /controller}}\n"
    )
    with pytest.raises(
        ConfigError, match=r"'events\[0\]\.do\.unload_nodelet\.manager' = 'nodelet_manager'"
    ):
        load_scenario(path)


def test_resume_runs_only_trials_without_a_finished_record(tmp_path):
    def write(scenario, seed, status):
        rec = {"record_version": RECORD_VERSION, "status": status, "seed": seed}
        atomic_write_json(trial_path(tmp_path, TASK, "reactive", str(scenario), seed), rec)

    ft = FAULT_DIR / "ft_silent.yaml"
    write(BASELINE_SCENARIO, 1, "finished")
    write(ft, 2, "finished")
    write(ft, 1, "error")  # errors are retried
    pending = pending_trials([BASELINE, "ft_silent"], range(1, 3), tmp_path)
    assert [(name, seed) for name, _, seed in pending] == [
        (BASELINE, 2),
        ("ft_silent", 1),
    ]


def test_workers_below_one_are_refused_with_the_option_named(capsys, tmp_path):
    assert main(["--workers", "0", "--out", str(tmp_path)]) == 2
    assert "--workers 0" in capsys.readouterr().err


def test_the_table_counts_entries_left_out_as_pushes_beside_the_violations():
    row = {"fault": BASELINE, "success": True}
    base = [
        {**row, "seed": s, "safety_violations": v, "safety_external": e}
        for s, v, e in ((1, 0, 2), (2, 1, 3))
    ]
    assert "| 2/2 | 1 | 5 |" in table(base)
    # a record from before the push rule has no count: the group's count is unknown, not 0
    base[1]["safety_external"] = None
    assert "| 2/2 | 1 | – |" in table(base)
