"""Aggregate trial records into summary.json, a markdown table and the paper-style figures."""

from __future__ import annotations

import json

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
        }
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
    unmonitored = e.get("safety_unmonitored", 0)
    return text + (f" ({unmonitored} trials unmonitored)" if unmonitored else "")


def markdown_table(entries) -> str:
    lines = [
        "| task | method | condition | trials | successes | success rate | balls removed | "
        "≥ 1 ball | paper (n = 10) | safety violations |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for e in entries:
        paper = "figure 7 only"
        if e["task"] == "drawer_opening":
            p = PAPER_DRAWER_SUCCESSES.get((e["method"], e["condition"]))
            paper = "–" if p is None else f"{p}/10"
        lines.append(
            f"| {e['task']} | {e['method']} | {e['condition']} | {e['trials']} | "
            f"{e['successes']} | {_pct(e['success_rate'])} | "
            f"{_pct(e.get('balls_removed_fraction'))} | {_pct(e.get('at_least_one_fraction'))} | "
            f"{paper} | {_violations(e)} |"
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
