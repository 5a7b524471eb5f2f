"""Reliability report: seeded drawer episodes per injected fault, and how the graph coped.

  python -m online_behavior_selection.evaluation.reliability --faults all --trials 3 \
      --out DIR [--workers 2]

Each trial is one episode (evaluation/episode.py) with a fault scenario of
config/scenarios/faults/; finished trials are not repeated (resume). Per trial the analysis
takes the fault time from the simulator's disturbance log and reads the stamped
ControllerState, the belief's stale inputs and the joint velocity stream from the record:

  hold latency   fault fired -> the first ControllerState holding for the expected reason
                 (stamped by the controller's tick), or, where the command stream stops instead
                 (joint states silent in lockstep, nodelet unloaded), fired -> last command
  requirement    input age at the hold (the "(x s old)" of the hold reason: the time since the
                 last sample actually received) <= the configured timeout + two control
                 periods; for a stopped stream: the last command no later than two
                 periods after the fault took effect (the simulator logs when the injection
                 completed, e.g. the manager's unload service returned)
  resumed        a ControllerState running again after the hold
  success        the drawer opened (the episode's ground-truth judge)
"""

from __future__ import annotations

import argparse
import concurrent.futures
import datetime
import pathlib
import re
import subprocess
import sys
from dataclasses import dataclass

import yaml

from ..common.atomic_write import atomic_write_text
from .records import (
    TRIALS_PACK,
    json_text,
    load_records,
    packed_only,
    read_record,
    trial_path,
)

PACKAGE_ROOT = pathlib.Path(__file__).resolve().parents[3]
FAULT_DIR = PACKAGE_ROOT / "config" / "scenarios" / "faults"
CONTROLLER_CONFIG = PACKAGE_ROOT / "config" / "controller.yaml"
TASK = "drawer_opening"
FIRED = re.compile(r"t=([0-9.]+) s event \d+: (\w+)")
DONE = re.compile(r"^fault: t=([0-9.]+) s ")
AGE = re.compile(r"\(([0-9.eE+-]+) s old\)")


# the controller's own staleness check, or the supervisor's HOLD for the same reason if its
# watchdog timer fires first
WRENCH_HOLD = ("wrench stale", "HOLD selected: stale input: wrench")
# a killed supervisor: the controller's wrench timeout, or - if the respawned supervisor is
# quicker than that timeout - its own start-up HOLD ("waiting for wrench and pose", "taring")
SUPERVISOR_GONE = (*WRENCH_HOLD, "HOLD selected: ")


@dataclass(frozen=True)
class Fault:
    name: str
    action: str  # the scenario action that injects it
    mode: str  # "hold": the controller holds; "stream_stops": no more commands
    timeout_param: str | None  # controller.yaml key of the timeout that should trigger
    reason: tuple  # expected ControllerState hold reasons (prefixes), for mode "hold"
    duration_s: float | None  # how long the input is gone (None: until the node is back)


FAULTS = {
    f.name: f
    for f in (
        Fault("ft_silent", "silence_topic", "hold", "wrench_timeout", WRENCH_HOLD, 0.5),
        Fault("camera_silent", "silence_topic", "hold", "image_timeout", ("images stale",), 1.5),
        Fault("joint_states_silent", "silence_topic", "stream_stops", None, (), 0.3),
        Fault("supervisor_killed", "kill_node", "hold", "wrench_timeout", SUPERVISOR_GONE, None),
        Fault("nodelet_unloaded", "unload_nodelet", "stream_stops", None, (), None),
    )
}


BASELINE = "none"  # the undisturbed episode of the same seed
BASELINE_SCENARIO = PACKAGE_ROOT / "config" / "scenarios" / "none.yaml"


def trial_row(record, fault_name) -> dict:
    """The fields every row has, with or without a fault: outcome and the monitor's counts."""
    return {
        "fault": fault_name,
        "seed": record.get("seed"),
        "status": record.get("status"),
        "success": bool(record.get("outcome", {}).get("success", False)),
        "safety_violations": record.get("safety_violations"),
        "safety_external": record.get("safety_external"),
    }


def controller_params(path=CONTROLLER_CONFIG) -> dict:
    return yaml.safe_load(pathlib.Path(path).read_text())


def fault_time(record, action):
    """Simulated time the scenario fired the fault's action, from the disturbance log."""
    for _t, text in record.get("timeline", {}).get("disturbances", []):
        m = FIRED.search(text)
        if m and m.group(2) == action:
            return float(m.group(1))
    return None


def fault_done_time(record):
    """Simulated time a process fault's injection completed ("fault: t=..." log), or None."""
    for _t, text in record.get("timeline", {}).get("disturbances", []):
        m = DONE.search(text)
        if m:
            return float(m.group(1))
    return None


def analyse(record, fault: Fault, params: dict) -> dict:
    """One trial's fault figures (pure; see the module docstring)."""
    period = 1.0 / float(params["rate"])
    timeout = float(params[fault.timeout_param]) if fault.timeout_param else 0.0
    out = {
        **trial_row(record, fault.name),
        "timeout_s": timeout,
        "allowed_s": round(timeout + 2 * period, 4),
    }
    if record.get("status") != "finished":
        out["note"] = record.get("error", "episode did not finish")
        return out
    tl = record["timeline"]
    t_f = fault_time(record, fault.action)
    out["fault_t"] = t_f
    if t_f is None:
        out["note"] = "the fault never fired"
        return out
    states = [row for row in tl.get("controller_state", []) if row[0] >= t_f - 1e-9]
    hold = None
    if fault.mode == "hold":
        hold = next((r for r in states if r[1] and r[2].startswith(fault.reason)), None)
        if hold is not None:
            out["hold_latency_s"] = round(hold[0] - t_f, 4)
            out["hold_reason"] = hold[2]
            age = AGE.search(hold[4]) if len(hold) > 4 else None
            if age:
                out["input_age_at_hold_s"] = float(age.group(1))
        else:
            first = next((r for r in states if r[1]), None)
            out["hold_reason"] = first[2] if first else None
            out["note"] = f"no {fault.reason} hold after the fault"
    else:
        ticks = tl.get("controller_ticks", [])
        stop = next((r for r in ticks if r[1] == "stopped" and r[0] >= t_f - 0.01), None)
        done = fault_done_time(record)
        out["fault_done_t"] = done
        if stop is not None:
            out["hold_latency_s"] = round(max(0.0, stop[0] - t_f), 4)
            out["last_command_after_done_s"] = None if done is None else round(stop[0] - done, 4)
            again = next((r for r in ticks if r[1] == "ticking" and r[0] > stop[0]), None)
            # simulated time without commands (lockstep: the simulator waits for an absent
            # node up to its lockstep_timeout, so a fast restart can hide in that wait)
            out["stream_gap_s"] = None if again is None else round(again[0] - stop[0], 4)
            out["hold_reason"] = "command stream stopped (driver holds)"
            hold = [stop[0], True, "stream stopped"]
        else:
            out["note"] = "the command stream did not stop"
        first = next((r for r in states if r[1]), None)
        if first is not None:
            out["controller_state_reason"] = first[2]
    if "input_age_at_hold_s" in out:
        out["within_requirement"] = out["input_age_at_hold_s"] <= out["allowed_s"] + 1e-9
    elif fault.mode == "hold" and "hold_latency_s" in out:
        # a hold without an input age (a supervisor HOLD): it must come before the timeout
        # would have held anyway
        out["within_requirement"] = out["hold_latency_s"] <= out["allowed_s"] + 1e-9
    elif out.get("last_command_after_done_s") is not None:
        out["within_requirement"] = out["last_command_after_done_s"] <= out["allowed_s"] + 1e-9
    elif "hold_latency_s" in out:
        out["within_requirement"] = out["hold_latency_s"] <= out["allowed_s"] + 1e-9
    if fault.timeout_param == "image_timeout" and hold is not None:
        # images matter only to IBVS: if another controller ran when the timeout ran out, the
        # hold is due on the first IBVS tick after it
        due = t_f + timeout
        ibvs = next((r for r in states if r[0] >= due and "ibvs" in (r[3] or "")), None)
        before = [r for r in states if r[0] <= due]
        running = before[-1][3] if before else None
        out["controller_at_timeout"] = running
        if running and "ibvs" not in running and ibvs is not None:
            out["hold_latency_after_ibvs_selected_s"] = round(hold[0] - ibvs[0], 4)
            out["within_requirement"] = hold[0] - max(ibvs[0], due) <= 2 * period + 1e-9
    stale = set()
    horizon = t_f + (fault.duration_s or 5.0) + 1.0
    for t, names in tl.get("stale_inputs", []):
        if t_f - 1e-9 <= t <= horizon:
            stale.update(names)
    out["belief_stale_inputs"] = sorted(stale)
    if hold is not None:
        resumed = next((r for r in states if r[0] > hold[0] and not r[1]), None)
        out["resumed_after_s"] = None if resumed is None else round(resumed[0] - t_f, 3)
    return out


def _fmt(x, unit=""):
    if x is None:
        return "–"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, float):
        return f"{x * 1e3:.0f} ms" if unit == "ms" else f"{x:g}{unit}"
    return str(x)


def _span(values, scale=1e3, unit=" ms"):
    if not values:
        return "–"
    lo, hi = min(values) * scale, max(values) * scale
    return f"{lo:.0f}{unit}" if round(lo) == round(hi) else f"{lo:.0f}–{hi:.0f}{unit}"


def _safety(rows) -> str:
    """The violation count and the monitor's count of entries it left out as pushes; records
    from before the push rule have no such count, so a group with one of them shows –."""
    viol = sum(r.get("safety_violations") or 0 for r in rows)
    external = [r.get("safety_external") for r in rows]
    shown = "–" if None in external else str(sum(external))
    return f"{viol} | {shown}"


def table(rows) -> str:
    lines = [
        "| fault | seeds | fault → hold / stream stop | input age at hold | allowed | within "
        "| reason (ControllerState) | belief stale | resumed | task succeeded "
        "| safety violations | entries under a force on the hand (not violations) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    base = [r for r in rows if r["fault"] == BASELINE]
    if base:
        ok = sum(1 for r in base if r["success"])
        seeds = ", ".join(str(r["seed"]) for r in base)
        lines.append(
            f"| no fault (baseline, seeds {seeds}) | {len(base)} | – | – | – | – | – | – | – | "
            f"{ok}/{len(base)} | {_safety(base)} |"
        )
    for name in FAULTS:
        rs = [r for r in rows if r["fault"] == name]
        if not rs:
            continue
        latency = [r["hold_latency_s"] for r in rs if "hold_latency_s" in r]
        ages = [r["input_age_at_hold_s"] for r in rs if "input_age_at_hold_s" in r]
        within = sum(1 for r in rs if r.get("within_requirement"))
        reasons = sorted({r.get("hold_reason") or "–" for r in rs})
        stale = sorted({s for r in rs for s in r.get("belief_stale_inputs", [])})
        resumed = sum(1 for r in rs if r.get("resumed_after_s") is not None)
        ok = sum(1 for r in rs if r["success"])
        lines.append(
            f"| {name} | {len(rs)} | {_span(latency)} | {_span(ages)} | "
            f"{1e3 * rs[0]['allowed_s']:.0f} ms | {within}/{len(rs)} | {'; '.join(reasons)} | "
            f"{', '.join(stale) or '–'} | {resumed}/{len(rs)} | {ok}/{len(rs)} | {_safety(rs)} |"
        )
    return "\n".join(lines) + "\n"


def pending_trials(faults, seeds, out_dir, method="reactive"):
    """(fault name, scenario path, seed) of every trial without a finished record, fault by
    fault: finished trials are not repeated (resume); errored or interrupted ones are."""
    out_dir = pathlib.Path(out_dir)
    pending = []
    for name in faults:
        scenario = BASELINE_SCENARIO if name == BASELINE else FAULT_DIR / f"{name}.yaml"
        for seed in seeds:
            previous = read_record(trial_path(out_dir, TASK, method, str(scenario), seed))
            if previous is None or previous.get("status") != "finished":
                pending.append((name, scenario, seed))
    return pending


def run(faults, seeds, out_dir, sim_timeout, method="reactive", workers=1):
    """faults may include BASELINE: the same seeds without a fault, for comparison. Each
    episode is its own process with its own ROS master (episode.py), so `workers` of them run
    side by side; lockstep makes their outcomes independent of the load."""
    out_dir = pathlib.Path(out_dir)

    def run_one(trial):
        name, scenario, seed = trial
        cmd = [sys.executable, "-m", "online_behavior_selection.evaluation.episode"]
        cmd += ["--task", TASK, "--method", method, "--condition", str(scenario)]
        cmd += ["--seed", str(seed), "--out", str(out_dir), "--sim-timeout", str(sim_timeout)]
        print(f"reliability: {name} seed {seed}", flush=True)
        subprocess.run(cmd, check=False)

    pending = pending_trials(faults, seeds, out_dir, method)
    with concurrent.futures.ThreadPoolExecutor(max_workers=max(1, workers)) as pool:
        list(pool.map(run_one, pending))
    return report(out_dir)


def report_rows(records, params) -> list:
    """One row per baseline or fault record, in the table's order; params: controller.yaml of
    the tree that ran the episodes (its timeouts are the requirement)."""
    rows = []
    for rec in records:
        if rec.get("condition") in FAULTS:
            rows.append(analyse(rec, FAULTS[rec["condition"]], params))
        elif rec.get("condition") == BASELINE:
            rows.append(trial_row(rec, BASELINE))
    order = [BASELINE, *FAULTS]
    rows.sort(key=lambda r: (order.index(r["fault"]), r["seed"] or 0))
    return rows


def report_texts(rows) -> dict:
    """{file name: text} of reliability.json and reliability.md."""
    return {"reliability.json": json_text(rows), "reliability.md": table(rows)}


def report(out_dir, params=None):
    """Analyse the records of out_dir (trials/ or its pack) and write the table beside them."""
    out_dir = pathlib.Path(out_dir)
    rows = report_rows(load_records(out_dir), controller_params() if params is None else params)
    for name, text in report_texts(rows).items():
        atomic_write_text(out_dir / name, text)
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description="Seeded fault-injection episodes and their table.")
    ap.add_argument(
        "--faults",
        default="all",
        help=f"comma list of {[BASELINE, *FAULTS]} ('none': no fault, the baseline) or 'all'",
    )
    ap.add_argument("--trials", type=int, default=3, help="seeds 1..N per fault")
    ap.add_argument("--first-seed", type=int, default=1)
    ap.add_argument("--sim-timeout", type=float, default=45.0, help="simulated s per episode")
    ap.add_argument("--out", default=f"results/reliability_{datetime.date.today().isoformat()}")
    ap.add_argument("--report-only", action="store_true", help="re-analyse existing records")
    ap.add_argument("--workers", type=int, default=1, help="episodes run side by side")
    a = ap.parse_args(argv)
    faults = [BASELINE, *FAULTS] if a.faults == "all" else a.faults.split(",")
    unknown = [f for f in faults if f not in FAULTS and f != BASELINE]
    if unknown:
        print(f"reliability: error: --faults {unknown}: not in {list(FAULTS)}", file=sys.stderr)
        return 2
    seeds = range(a.first_seed, a.first_seed + a.trials)
    if a.workers < 1:
        print(f"reliability: error: --workers {a.workers}: must be at least 1", file=sys.stderr)
        return 2
    if a.report_only:
        rows = report(a.out)
    elif packed_only(a.out):
        print(
            f"reliability: error: --out {a.out}: its records are packed in {TRIALS_PACK}; "
            f"unpack them to resume (tar -xJf {a.out}/{TRIALS_PACK} -C {a.out})",
            file=sys.stderr,
        )
        return 2
    else:
        rows = run(faults, seeds, a.out, a.sim_timeout, workers=a.workers)
    print(table(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
