"""Aggregate trial records into summary.json, summary.md and the figures: success with Wilson
95 % intervals (the paper's figures 6 and 7), and the supervisor's switching against the true
phase (evaluation/switching.py)."""

from __future__ import annotations

import collections
import json
import math
import statistics

from ..common.atomic_write import atomic_write_text
from . import figures
from .records import json_text
from .switching import cell_switching, controller_states

CONDITIONS = ("none", "light", "strong")
METHODS = ("reactive", "linear")

# Baum & Brock §V, n = 10 per cell. The grasping results are given only as a figure.
PAPER_DRAWER_SUCCESSES = {
    ("reactive", "none"): 10,
    ("linear", "none"): 10,
    ("reactive", "light"): 10,
    ("linear", "light"): 0,
    ("reactive", "strong"): 10,
    ("linear", "strong"): 0,
}


# A safety entry that begins this soon after a scripted disturbance began is counted as caused
# by it (the push moves the arm; the controller did not command that speed).
AFTER_DISTURBANCE_S = 2.0


# The simulator's true phase of a hand closed on the handle (simulation/ground_truth.py,
# drawer_phase). A drawer can also open with the bar hooked by the fingers and never pass it.
TRUE_GRASP_PHASE = "handle_grasped"


# two-sided 95 %: the normal distribution's 0.975 quantile
Z_95 = 1.959963984540054


def wilson_interval(successes, trials, z=Z_95):
    """Wilson score interval [low, high] of a binomial fraction; None for no trials. Unlike
    p +- z*sqrt(p(1-p)/n) it stays inside [0, 1] and is not empty at 0/n or n/n."""
    if trials <= 0:
        return None
    p, n, z2 = successes / trials, trials, z * z
    centre = (p + z2 / (2 * n)) / (1 + z2 / n)
    half = z * math.sqrt(p * (1 - p) / n + z2 / (4 * n * n)) / (1 + z2 / n)
    # at 0/n and n/n the bound is exactly 0 or 1; rounding would leave it a hair inside
    low = 0.0 if successes <= 0 else max(0.0, centre - half)
    high = 1.0 if successes >= trials else min(1.0, centre + half)
    return [low, high]


def disturbance_starts(record) -> list:
    """Simulated times at which the record's scripted disturbances began."""
    timeline = record.get("timeline") or {}
    return [float(t) for t, _text in timeline.get("disturbances") or []]


def split_safety_events(events, starts, after=AFTER_DISTURBANCE_S):
    """(after_disturbance, other) counts by kind; after = began within `after` s after a start."""
    caused, other = collections.Counter(), collections.Counter()
    for t, kind in events:
        if any(0.0 <= t - s <= after for s in starts):
            caused[kind] += 1
        else:
            other[kind] += 1
    return caused, other


def _safety_fields(finished) -> dict:
    by_kind, caused, other = collections.Counter(), collections.Counter(), collections.Counter()
    # entries the monitor counted apart, as made by a force on the hand (safety/envelope.py);
    # None when no record has them (records written before the monitor kept them)
    external, external_scripted = [], collections.Counter()
    for r in finished:
        by_kind.update({k: v for k, v in (r.get("safety_violations_by_kind") or {}).items() if v})
        starts = disturbance_starts(r)
        if r.get("safety_events") is not None:
            c, o = split_safety_events(r["safety_events"], starts)
            caused.update(c)
            other.update(o)
        if r.get("safety_external") is not None:
            external.append(r["safety_external"])
        if r.get("safety_external_events") is not None:
            external_scripted.update(split_safety_events(r["safety_external_events"], starts)[0])
    return {
        "safety_violations_by_kind": dict(sorted(by_kind.items())),
        "safety_after_disturbance": sum(caused.values()),
        "safety_otherwise": sum(other.values()),
        "safety_external": sum(external) if external else None,
        "safety_external_after_disturbance": sum(external_scripted.values()),
    }


def _opened_without_true_grasp(finished):
    """Drawer successes whose true-phase timeline never had the handle grasped; None when a
    success has no such timeline."""
    phases = [
        (r.get("timeline") or {}).get("true_phase") for r in finished if r["outcome"]["success"]
    ]
    if any(p is None for p in phases):
        return None
    return sum(1 for p in phases if TRUE_GRASP_PHASE not in {name for _t, name in p})


def map_changes(record):
    """(changes of the MAP state, most changes within one second of simulated time) of a
    record; None when it has no MAP timeline. A change in every cycle is the flicker between
    near-equal contact states, apart from the changes the task needs."""
    timeline = (record.get("timeline") or {}).get("map_state")
    if timeline is None:
        return None
    times = [float(t) for t, _state in timeline[1:]]  # the first entry is the initial MAP
    per_second = collections.Counter(int(t // 1.0) for t in times)
    return len(times), max(per_second.values(), default=0)


def _map_change_fields(finished):
    counts = [map_changes(r) for r in finished]
    if not counts or any(c is None for c in counts):
        return {"median_map_changes": None, "peak_map_changes_per_s": None}
    return {
        "median_map_changes": statistics.median(c[0] for c in counts),
        "peak_map_changes_per_s": max(c[1] for c in counts),
    }


def _lockstep_give_ups(finished):
    counts = [r.get("lockstep_counts") for r in finished if "lockstep_counts" in r]
    if not counts:
        return None
    return sum(
        1 for c in counts if c and (c.get("lockstep_timeouts", 0) or c.get("frame_ack_timeouts", 0))
    )


def summarize(records, states_of=None) -> list:
    """One entry per (task, method, condition). states_of: {task: {controller: state}} for the
    linear node (default: the task files in config/tasks)."""
    states_of = dict(states_of or {})
    cells = {}
    for r in records:
        key = (r["task"], r["method"], r["condition"])
        cells.setdefault(key, []).append(r)
    entries = []
    for (task, method, condition), recs in sorted(cells.items()):
        finished = [r for r in recs if r["status"] == "finished"]
        successes = sum(1 for r in finished if r["outcome"]["success"])
        e = {
            "task": task,
            "method": method,
            "condition": condition,
            "trials": len(finished),
            "errors": len(recs) - len(finished),
            "successes": successes,
            "success_rate": successes / len(finished) if finished else None,
            "success_rate_ci95": wilson_interval(successes, len(finished)),
            "mean_sim_duration_s": (
                sum(r["outcome"]["sim_duration_s"] for r in finished) / len(finished)
                if finished
                else None
            ),
            # the episode stores the monitor's count next to the outcome; None = no monitor
            "safety_violations": sum(r.get("safety_violations") or 0 for r in finished),
            "safety_unmonitored": sum(1 for r in finished if r.get("safety_violations") is None),
            **_safety_fields(finished),
            # trials in which the simulator gave up waiting for an ack (load got into the
            # outcome); None when no record says (records from before lockstep_counts)
            "lockstep_give_ups": _lockstep_give_ups(finished),
            **_map_change_fields(finished),
        }
        # Drawer: open; grasping: all balls out. Failed trials have no time and are left out.
        times = [r["outcome"].get("success_time_s") for r in finished]
        times = [t for t in times if t is not None]
        e["median_success_time_s"] = statistics.median(times) if times else None
        if task == "drawer_opening":
            e["opened_without_true_grasp"] = _opened_without_true_grasp(finished)
        if task == "ball_grasping" and finished:
            balls = [r["outcome"]["balls_removed"] for r in finished]
            total = [r["outcome"]["balls_total"] for r in finished]
            at_least_one = sum(1 for b in balls if b >= 1)
            e["balls_removed_fraction"] = sum(balls) / sum(total) if sum(total) else 0.0
            # each of the cell's balls counted as a trial of its own (see markdown_notes)
            e["balls_removed_ci95"] = wilson_interval(sum(balls), sum(total))
            e["at_least_one_fraction"] = at_least_one / len(finished)
            e["at_least_one_ci95"] = wilson_interval(at_least_one, len(finished))
        if finished and task not in states_of:
            states_of[task] = controller_states(task)
        e["switching"] = cell_switching(finished, states_of.get(task)) if finished else None
        entries.append(e)
    return entries


def _pct(x, interval=None):
    if x is None:
        return "–"
    text = f"{100.0 * x:.0f} %"
    if interval is not None:
        text += f" ({100.0 * interval[0]:.0f}–{100.0 * interval[1]:.0f})"
    return text


def _violations(e):
    text = str(e.get("safety_violations", 0))
    if e.get("safety_violations_by_kind"):
        kinds = ", ".join(f"{k} {v}" for k, v in e["safety_violations_by_kind"].items())
        text += f" ({kinds}; {e.get('safety_after_disturbance', 0)} within "
        text += f"{AFTER_DISTURBANCE_S:g} s after a disturbance)"
    unmonitored = e.get("safety_unmonitored", 0)
    return text + (f" ({unmonitored} trials unmonitored)" if unmonitored else "")


def _external(e):
    if e.get("safety_external") is None:
        return "–"
    return (
        f"{e['safety_external']} ({e.get('safety_external_after_disturbance', 0)} within "
        f"{AFTER_DISTURBANCE_S:g} s after a scripted disturbance)"
    )


def _successes(e):
    hooked = e.get("opened_without_true_grasp")
    return (
        f"{e['successes']} ({hooked} without the handle grasped)" if hooked else str(e["successes"])
    )


def _map_changes(e):
    if e.get("median_map_changes") is None:
        return "–"
    return f"{e['median_map_changes']:g} ({e['peak_map_changes_per_s']} in 1 s)"


def _seconds(x):
    return "–" if x is None else f"{x:.1f} s"


def markdown_table(entries) -> str:
    lines = [
        "| task | method | condition | trials | successes | success rate (95 % interval) | "
        "balls removed (95 % interval) | ≥ 1 ball (95 % interval) | "
        "median time to done (open; all balls out) | paper (n = 10) | "
        "safety violations | entries under a force on the hand (not violations) | "
        "trials with a lockstep give-up | MAP changes per trial, median (most in 1 s) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for e in entries:
        paper = "figure 7 only"
        if e["task"] == "drawer_opening":
            p = PAPER_DRAWER_SUCCESSES.get((e["method"], e["condition"]))
            paper = "–" if p is None else f"{p}/10"
        lines.append(
            f"| {e['task']} | {e['method']} | {e['condition']} | {e['trials']} | "
            f"{_successes(e)} | {_pct(e['success_rate'], e.get('success_rate_ci95'))} | "
            f"{_pct(e.get('balls_removed_fraction'), e.get('balls_removed_ci95'))} | "
            f"{_pct(e.get('at_least_one_fraction'), e.get('at_least_one_ci95'))} | "
            f"{_seconds(e.get('median_success_time_s'))} | {paper} | {_violations(e)} | "
            f"{_external(e)} | "
            f"{'–' if e.get('lockstep_give_ups') is None else e['lockstep_give_ups']} | "
            f"{_map_changes(e)} |"
        )
    return "\n".join(lines) + "\n"


INTERVAL_NOTE = (
    "Intervals are Wilson 95 % score intervals of the fraction over the cell's trials. For "
    "balls removed the interval is over the cell's 3n balls, each counted as a trial of its "
    "own; the balls of one trial are not independent, so the true uncertainty is wider."
)


def _spread(d, pct=False):
    if d is None:
        return "–"
    if pct:
        return f"{100 * d['median']:.0f} % ({100 * d['min']:.0f}–{100 * d['max']:.0f})"
    return f"{d['median']:g} ({d['min']:g}–{d['max']:g})"


SWITCHING_NOTE = (
    "Switching against the simulator's true phase (evaluation/switching.py), per trial, "
    "median (min–max) over the cell's trials. The decision state is the MAP state for "
    "reactive and the linear node (the state whose controller was commanded) for linear; the "
    "filter's MAP is the Belief's map_state, which the linear selector does not use. Time is "
    "weighted over the span where both are known. The true phases are the task's states by "
    "name, but not at the same moments (e.g. drawer_open is opening ≥ 0.20 m, the task's state "
    "is the pull at the stop; handle_grasped needs inflation ≥ 0.5): see switching.py."
)


def _order(known, value):
    return (known.index(value), "") if value in known else (len(known), value)


def switching_tables(entries) -> str:
    """Per task: a table of the switching figures per cell, then each cell's confusion matrix."""
    out = []
    for task in sorted({e["task"] for e in entries}):
        rows = sorted(
            (e for e in entries if e["task"] == task and e.get("switching")),
            key=lambda e: (_order(METHODS, e["method"]), _order(CONDITIONS, e["condition"])),
        )
        if not rows:
            continue
        out += [
            f"### {task}: switching against the true phase",
            "",
            "| method | condition | trials | decision state = true phase | filter's MAP = "
            "true phase | true-phase changes | MAP changes | decision-state changes | "
            "controller switches | median MAP changes / median true-phase changes |",
            "|---|---|---|---|---|---|---|---|---|---|",
        ]
        for e in rows:
            w = e["switching"]
            truth, maps = w["true_phase_changes"], w["map_changes"]
            ratio = (
                f"{maps['median'] / truth['median']:.1f}"
                if truth and maps and truth["median"]
                else "–"
            )
            out.append(
                f"| {e['method']} | {e['condition']} | {w['trials']} | "
                f"{_spread(w['agreement'], pct=True)} | {_spread(w['map_agreement'], pct=True)} | "
                f"{_spread(truth)} | {_spread(maps)} | {_spread(w['decision_changes'])} | "
                f"{_spread(w['controller_switches'])} | {ratio} |"
            )
        out.append("")
        for e in rows:
            c = e["switching"]["confusion"]
            out += [
                f"{task} · {e['method']} · {e['condition']}: time in each true phase (rows, "
                f"normalised) by {e['switching']['decision_state']} (columns); · = never",
                "",
                "| true phase ↓ / decided → | " + " | ".join(c["columns"]) + " | seconds |",
                "|---" * (len(c["columns"]) + 2) + "|",
            ]
            for name, fractions, seconds in zip(
                c["rows"], c["row_fractions"], c["seconds"], strict=True
            ):
                cells = [
                    "–" if f is None else "·" if s == 0 else f"{100 * f:.0f} %"
                    for f, s in zip(fractions, seconds, strict=True)
                ]
                out.append(f"| {name} | " + " | ".join(cells) + f" | {sum(seconds):.1f} |")
            out.append("")
    return "\n".join(out)


def markdown_report(entries) -> str:
    """summary.md: the results table, the intervals' meaning, the switching tables."""
    parts = [markdown_table(entries), INTERVAL_NOTE + "\n"]
    switching = switching_tables(entries)
    if switching:
        parts += ["## Switching against the true phase\n", SWITCHING_NOTE + "\n", switching]
    return "\n".join(parts)


def summary_texts(entries, meta=None) -> dict:
    """{file name: text} of summary.json and summary.md for the summarised cells."""
    return {
        "summary.json": json_text({"meta": meta or {}, "cells": entries}),
        "summary.md": markdown_report(entries),
    }


def write_summary(records, out_dir, meta=None) -> list:
    entries = summarize(records)
    for name, text in summary_texts(entries, meta).items():
        atomic_write_text(f"{out_dir}/{name}", text)
    figures.plot_success_figures(entries, out_dir)
    figures.plot_confusion_figures(entries, out_dir)
    return entries


def load_summary(out_dir):
    with open(f"{out_dir}/summary.json") as f:
        return json.load(f)
