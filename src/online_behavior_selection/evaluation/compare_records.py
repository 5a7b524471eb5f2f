"""`compare_records A B`: are two runs' trial records the same behaviour?

Lockstep episodes are deterministic in everything timed by sample stamps: the MAP timeline and
belief trace (Belief stamps), the controller's state timeline (ControllerState stamps), the
order of the commands the controller got. Those must be identical for the same trial in two runs
of behaviour-preserving trees, over the span both records cover (the judge stops by receipt
time), but for the start-up HOLD's first tick, a known race (reported as a note). Entries the
judge times by receipt (ground truth, commands,
disturbances, hence success_time_s and sim_duration_s) move with the load and with how often
/clock ticks; for them the largest time difference is reported, and the outcome must agree.

    python -m online_behavior_selection.evaluation.compare_records RUN_A RUN_B
exits 0 when every trial present in both is the same behaviour, 1 otherwise.
"""

from __future__ import annotations

import argparse
import json
import sys

from .records import load_records

# timeline keys whose entries carry sample stamps: equal to the letter
STAMPED = ("map_state", "belief", "controller_state")
TRACE_S = 0.05  # the judge's belief-trace interval (evaluation/monitor.py)
STARTUP_S = 0.1  # the supervisor's tare at start: 50 samples at 500 Hz (config/supervisor.yaml)
# timeline keys timed by receipt: [t, ...] rows whose payload (after t) must be equal
BY_RECEIPT = ("controller", "true_phase", "disturbances")
# outcome keys that do not depend on receipt times (the switch and hold counts do: the judge
# may connect before or after the latched start-up HOLD is replaced)
OUTCOME = ("success", "balls_removed", "removed_ball_ids")


def trial_key(record) -> tuple:
    return (record["task"], record["method"], record["condition"], int(record["seed"]))


def _after_startup_holds(rows):
    """The command timeline from the first controller that is not the start-up HOLD."""
    first = next((i for i, row in enumerate(rows) if row[1] != "hold"), len(rows))
    return rows[first:]


def _max_dt(rows_a, rows_b) -> float:
    return max((abs(a[0] - b[0]) for a, b in zip(rows_a, rows_b, strict=False)), default=0.0)


def _last_stamp(timeline) -> float:
    return max((rows[-1][0] for key in STAMPED if (rows := timeline.get(key))), default=0.0)


def compare(a: dict, b: dict) -> dict:
    """{"same": bool, "differences": [text], "notes": [text], "max_receipt_dt_s": float}."""
    diffs, notes = [], []
    ta, tb = a.get("timeline") or {}, b.get("timeline") or {}
    # The judge stops by receipt time, so one record may run a little longer: compare the span
    # both cover, less one belief-trace interval.
    end = min(_last_stamp(ta), _last_stamp(tb)) - TRACE_S
    for key in STAMPED:
        ra = [r for r in ta.get(key) or [] if r[0] <= end]
        rb = [r for r in tb.get(key) or [] if r[0] <= end]
        if key == "controller_state":
            # doc/interfaces.md, Lockstep: the start-up HOLD may reach the controller a tick
            # later (a supervisor message of t - 2 ms read after the joint state of t)
            sa = [r for r in ra if r[0] < STARTUP_S]
            sb = [r for r in rb if r[0] < STARTUP_S]
            if sa != sb:
                notes.append(f"timeline.{key}: start-up rows (t < {STARTUP_S} s) differ")
            ra, rb = ra[len(sa) :], rb[len(sb) :]
        if ra != rb:
            first = next(
                (i for i, (x, y) in enumerate(zip(ra, rb, strict=False)) if x != y),
                min(len(ra), len(rb)),
            )
            diffs.append(f"timeline.{key}: {len(ra)} vs {len(rb)} rows, first differs at {first}")
    receipt_dt = 0.0
    for key in BY_RECEIPT:
        ra, rb = ta.get(key) or [], tb.get(key) or []
        if key == "controller":
            ra, rb = _after_startup_holds(ra), _after_startup_holds(rb)
        if [r[1:] for r in ra] != [r[1:] for r in rb]:
            diffs.append(f"timeline.{key}: payloads differ ({len(ra)} vs {len(rb)} rows)")
        else:
            receipt_dt = max(receipt_dt, _max_dt(ra, rb))
    oa, ob = a.get("outcome") or {}, b.get("outcome") or {}
    for key in OUTCOME:
        if oa.get(key) != ob.get(key):
            diffs.append(f"outcome.{key}: {oa.get(key)!r} vs {ob.get(key)!r}")
    for key in ("success_time_s", "sim_duration_s"):
        if oa.get(key) is not None and ob.get(key) is not None:
            receipt_dt = max(receipt_dt, abs(oa[key] - ob[key]))
    return {
        "same": not diffs,
        "differences": diffs,
        "notes": notes,
        "max_receipt_dt_s": round(receipt_dt, 4),
    }


def compare_runs(records_a, records_b) -> dict:
    by_a = {trial_key(r): r for r in records_a if r.get("status") == "finished"}
    by_b = {trial_key(r): r for r in records_b if r.get("status") == "finished"}
    common = sorted(set(by_a) & set(by_b))
    return {" / ".join(map(str, k)): compare(by_a[k], by_b[k]) for k in common}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run_a", help="a run folder (its trials/ are read)")
    ap.add_argument("run_b")
    ap.add_argument("--json", action="store_true", help="print the comparison as JSON")
    a = ap.parse_args(argv)
    result = compare_runs(load_records(a.run_a), load_records(a.run_b))
    if not result:
        print("compare_records: error: no finished trial is in both runs", file=sys.stderr)
        return 2
    if a.json:
        print(json.dumps(result, indent=1))
    else:
        for trial, r in result.items():
            verdict = "same" if r["same"] else "DIFFERENT"
            print(f"{trial}: {verdict} (receipt times within {r['max_receipt_dt_s']} s)")
            for d in r["differences"]:
                print(f"    {d}")
            for n in r["notes"]:
                print(f"    note: {n}")
    return 0 if all(r["same"] for r in result.values()) else 1


if __name__ == "__main__":
    sys.exit(main())
