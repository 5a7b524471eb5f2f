"""Aggregate trial records into summary.json, a markdown table and the paper-style figures."""

from __future__ import annotations

import collections
import json
import statistics

from .records import atomic_write_bytes, atomic_write_json, atomic_write_text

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
    # None when no record has them (records from before session 25)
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


def summarize(records) -> list:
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
            e["balls_removed_fraction"] = sum(balls) / sum(total) if sum(total) else 0.0
            e["at_least_one_fraction"] = sum(1 for b in balls if b >= 1) / len(finished)
        entries.append(e)
    return entries


def _pct(x):
    return "–" if x is None else f"{100.0 * x:.0f} %"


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
        "| task | method | condition | trials | successes | success rate | balls removed | "
        "≥ 1 ball | median time to done (open; all balls out) | paper (n = 10) | "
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
            f"{_successes(e)} | {_pct(e['success_rate'])} | "
            f"{_pct(e.get('balls_removed_fraction'))} | {_pct(e.get('at_least_one_fraction'))} | "
            f"{_seconds(e.get('median_success_time_s'))} | {paper} | {_violations(e)} | "
            f"{_external(e)} | "
            f"{'–' if e.get('lockstep_give_ups') is None else e['lockstep_give_ups']} | "
            f"{_map_changes(e)} |"
        )
    return "\n".join(lines) + "\n"


def plot_figures(entries, out_dir) -> list:
    """Figures 6 and 7 of the paper: success over the conditions, one line per method."""
    import io

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    written = []
    by = {(e["task"], e["method"], e["condition"]): e for e in entries}
    colours = {"reactive": "tab:blue", "linear": "tab:orange"}
    for task, title, fname in (
        ("drawer_opening", "Drawer opening", "fig6_drawer_success.png"),
        ("ball_grasping", "Grasping balls from the drawer", "fig7_grasping_success.png"),
    ):
        if not any(k[0] == task for k in by):
            continue
        fig, ax = plt.subplots(figsize=(5.0, 3.4), dpi=120)
        for method in METHODS:
            xs, solid, dashed, ns = [], [], [], []
            for i, cond in enumerate(CONDITIONS):
                e = by.get((task, method, cond))
                if e is None or not e["trials"]:
                    continue
                xs.append(i)
                ns.append(e["trials"])
                if task == "ball_grasping":
                    solid.append(e["at_least_one_fraction"])
                    dashed.append(e["balls_removed_fraction"])
                else:
                    solid.append(e["success_rate"])
            if not xs:
                continue
            label = (
                f"{method.capitalize()} (n = {min(ns)}–{max(ns)})"
                if min(ns) != max(ns)
                else (f"{method.capitalize()} (n = {ns[0]})")
            )
            ax.plot(xs, solid, "-o", color=colours[method], label=label)
            if dashed:
                ax.plot(xs, dashed, "--s", color=colours[method], label=f"{method}: balls / 3")
        ax.set_xticks(range(len(CONDITIONS)))
        ax.set_xticklabels(["No disturbance", "Light", "Strong"])
        ax.set_ylim(-0.05, 1.05)
        ax.set_ylabel(
            "≥ 1 ball removed (solid), balls / 3 (dashed)"
            if task == "ball_grasping"
            else "Success rate"
        )
        ax.set_title(title)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="lower left")
        fig.tight_layout()
        buf = io.BytesIO()
        fig.savefig(buf, format="png")
        plt.close(fig)
        path = f"{out_dir}/{fname}"
        atomic_write_bytes(path, buf.getvalue())
        written.append(path)
    return written


def write_summary(records, out_dir, meta=None) -> list:
    entries = summarize(records)
    atomic_write_json(f"{out_dir}/summary.json", {"meta": meta or {}, "cells": entries})
    atomic_write_text(f"{out_dir}/summary.md", markdown_table(entries))
    plot_figures(entries, out_dir)
    return entries


def load_summary(out_dir):
    with open(f"{out_dir}/summary.json") as f:
        return json.load(f)
