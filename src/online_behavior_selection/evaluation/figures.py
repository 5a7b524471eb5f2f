"""The evaluation's figures: success over the conditions with Wilson intervals (the paper's
figures 6 and 7), confusion matrices of the decided state against the true phase, and one
episode's belief over time. matplotlib is imported inside each function (Agg, no display)."""

from __future__ import annotations

import io
import math
import pathlib
import re

from ..common.atomic_write import atomic_write_bytes
from .switching import (
    HOLD_CONTROLLER,
    TRUE_PHASE_TO_STATE,
    controller_states,
    episode_end,
    segments,
    true_states,
)

CONDITIONS = ("none", "light", "strong")
METHODS = ("reactive", "linear")
CONDITION_LABELS = {"none": "No disturbance", "light": "Light", "strong": "Strong"}
METHOD_COLOURS = {"reactive": "tab:blue", "linear": "tab:orange"}
HOLD_COLOUR = "0.55"
UNKNOWN_COLOUR = "0.9"


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path):
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    _pyplot().close(fig)
    atomic_write_bytes(path, buf.getvalue())
    return str(path)


def _error_bars(values, intervals):
    """matplotlib's yerr rows (below, above) from [low, high] intervals."""
    return [
        [max(0.0, v - lo) for v, (lo, _hi) in zip(values, intervals, strict=True)],
        [max(0.0, hi - v) for v, (_lo, hi) in zip(values, intervals, strict=True)],
    ]


def plot_success_figures(entries, out_dir) -> list:
    """Figures 6 and 7 of the paper: success over the conditions, one line per method, with
    the Wilson 95 % interval of each point as an error bar."""
    plt = _pyplot()
    written = []
    by = {(e["task"], e["method"], e["condition"]): e for e in entries}
    for task, title, fname in (
        ("drawer_opening", "Drawer opening", "fig6_drawer_success.png"),
        ("ball_grasping", "Grasping balls from the drawer", "fig7_grasping_success.png"),
    ):
        if not any(k[0] == task for k in by):
            continue
        fig, ax = plt.subplots(figsize=(5.4, 3.6), dpi=120)
        for m_index, method in enumerate(METHODS):
            # the methods side by side, so that their error bars do not hide each other
            offset = (m_index - 0.5) * 0.08
            xs, solid, solid_ci, dashed, dashed_ci, ns = [], [], [], [], [], []
            for i, cond in enumerate(CONDITIONS):
                e = by.get((task, method, cond))
                if e is None or not e["trials"]:
                    continue
                xs.append(i + offset)
                ns.append(e["trials"])
                if task == "ball_grasping":
                    solid.append(e["at_least_one_fraction"])
                    solid_ci.append(e["at_least_one_ci95"])
                    dashed.append(e["balls_removed_fraction"])
                    dashed_ci.append(e["balls_removed_ci95"])
                else:
                    solid.append(e["success_rate"])
                    solid_ci.append(e["success_rate_ci95"])
            if not xs:
                continue
            n_text = f"n = {ns[0]}" if min(ns) == max(ns) else f"n = {min(ns)}–{max(ns)}"
            colour = METHOD_COLOURS[method]
            ax.errorbar(
                xs,
                solid,
                yerr=_error_bars(solid, solid_ci),
                fmt="-o",
                color=colour,
                capsize=3,
                label=f"{method.capitalize()} ({n_text})",
            )
            if dashed:
                ax.errorbar(
                    [x + 0.03 for x in xs],
                    dashed,
                    yerr=_error_bars(dashed, dashed_ci),
                    fmt="--s",
                    color=colour,
                    capsize=2,
                    alpha=0.8,
                    label=f"{method}: balls / 3",
                )
        ax.set_xticks(range(len(CONDITIONS)))
        ax.set_xticklabels([CONDITION_LABELS[c] for c in CONDITIONS])
        ax.set_ylim(-0.05, 1.05)
        ax.set_ylabel(
            "≥ 1 ball removed (solid), balls / 3 (dashed)"
            if task == "ball_grasping"
            else "Success rate"
        )
        ax.set_title(f"{title} (bars: Wilson 95 % intervals)", fontsize=10)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="best")
        fig.tight_layout()
        written.append(_save(fig, f"{out_dir}/{fname}"))
    return written


def plot_confusion_figures(entries, out_dir) -> list:
    """Per task: each cell's time-weighted confusion matrix (rows: true phase, normalised;
    columns: decided state), conditions down, reactive and linear side by side, one scale."""
    import numpy as np

    plt = _pyplot()
    written = []
    for task in sorted({e["task"] for e in entries}):
        cells = {
            (e["method"], e["condition"]): e
            for e in entries
            if e["task"] == task and e.get("switching")
        }
        conditions = [c for c in CONDITIONS if any((m, c) in cells for m in METHODS)]
        conditions += sorted({c for _m, c in cells} - set(conditions))
        if not conditions:
            continue
        k = max(len(e["switching"]["confusion"]["columns"]) for e in cells.values())
        size = 1.6 + 0.55 * k
        fig, axes = plt.subplots(
            len(conditions),
            len(METHODS),
            figsize=(2 * size + 1.2, size * len(conditions)),
            dpi=100,
            squeeze=False,
        )
        image = None
        for r, cond in enumerate(conditions):
            for c, method in enumerate(METHODS):
                ax = axes[r][c]
                e = cells.get((method, cond))
                if e is None:
                    ax.set_axis_off()
                    continue
                m = e["switching"]["confusion"]
                grid = np.array(
                    [[np.nan if f is None else f for f in row] for row in m["row_fractions"]],
                    dtype=float,
                )
                image = ax.imshow(grid, vmin=0.0, vmax=1.0, cmap="viridis")
                for i in range(grid.shape[0]):
                    if np.all(np.isnan(grid[i])):
                        ax.text(
                            (grid.shape[1] - 1) / 2,
                            i,
                            "phase never true",
                            ha="center",
                            va="center",
                            fontsize=7,
                            color="0.4",
                        )
                    for j in range(grid.shape[1]):
                        if not np.isnan(grid[i, j]) and grid[i, j] >= 0.005:
                            ax.text(
                                j,
                                i,
                                f"{100 * grid[i, j]:.0f}",
                                ha="center",
                                va="center",
                                fontsize=7,
                                color="white" if grid[i, j] < 0.6 else "black",
                            )
                ax.set_xticks(range(len(m["columns"])))
                ax.set_xticklabels(m["columns"], rotation=35, ha="right", fontsize=7)
                ax.set_yticks(range(len(m["rows"])))
                ax.set_yticklabels(m["rows"], fontsize=7)
                agreement = e["switching"]["agreement"]
                median = "–" if agreement is None else f"{100 * agreement['median']:.0f} %"
                ax.set_title(
                    f"{method} · {CONDITION_LABELS.get(cond, cond)} · n = "
                    f"{e['switching']['trials']}\nmedian agreement {median}",
                    fontsize=8,
                )
                if c == 0:
                    ax.set_ylabel("true phase", fontsize=8)
                decided = "MAP state" if method == "reactive" else "linear node"
                ax.set_xlabel(decided, fontsize=8)
        fig.suptitle(f"{task}: time in each true phase by decided state (% of the row)", fontsize=9)
        fig.tight_layout(rect=(0, 0, 0.9, 0.97))
        if image is not None:
            bar_ax = fig.add_axes((0.92, 0.2, 0.02, 0.6))
            fig.colorbar(image, cax=bar_ax, label="fraction of the true phase's time")
        written.append(_save(fig, f"{out_dir}/fig_switching_{task}.png"))
    return written


# "scenario: t=2.824 s event 0: push_ee" (simulation/scenario.py ScenarioRunner.step)
_SCENARIO_EVENT = re.compile(r"scenario: t=[\d.]+ s event (\d+): (\w+)")
# "experimenter: t=19.800 s took ball 1, lifted out, and put it aside" (scenario.py take_text)
_BALL_TAKEN = re.compile(r"experimenter: .*took ball (\d+)")
SHORT_ACTION = {
    "push_ee": "push",
    "hold_drawer": "drawer held",
    "pull_ball_from_hand": "ball pulled",
    "push_drawer_closed": "drawer pushed shut",
    "occlude_camera": "camera covered",
    "ft_bias": "FT bias",
    "silence_topic": "topic silenced",
}


def _scenario_events(record):
    """The record's scenario events by index, or {} when its file cannot be read here (a
    record from another checkout is looked up by file name in this one's config/scenarios)."""
    from ..simulation.scenario import load_scenario

    path = pathlib.Path(record.get("scenario") or "")
    local = pathlib.Path(__file__).resolve().parents[3] / "config" / "scenarios" / path.name
    for candidate in (path, local):
        if candidate.is_file():
            try:
                return {e["index"]: e["action"] for e in load_scenario(candidate)["events"]}
            except Exception:  # an unreadable scenario only costs the spans' lengths
                return {}
    return {}


def disturbance_spans(record) -> list:
    """[(start, end, short label)] of the record's disturbances; an event without a duration
    (a ball taken, a bias step, a hold for a number of pulls) is a span of zero length."""
    actions = _scenario_events(record)
    spans = []
    for t, text in (record.get("timeline") or {}).get("disturbances") or []:
        m = _SCENARIO_EVENT.match(text)
        taken = _BALL_TAKEN.match(text)
        if m:
            kind = m.group(2)
            duration = (actions.get(int(m.group(1))) or {}).get("duration") or 0.0
            label = SHORT_ACTION.get(kind, kind)
            if duration:
                label += f" {duration:g} s"
        elif taken:
            duration, label = 0.0, f"ball {taken.group(1)} taken"
        else:
            duration, label = 0.0, text.split(":")[0][:16]
        spans.append((float(t), float(t) + float(duration), label))
    return spans


def state_colours(states) -> dict:
    """One colour per task state, in task order, shared by every panel."""
    plt = _pyplot()
    cmap = plt.get_cmap("tab10")
    return {s: cmap(i % 10) for i, s in enumerate(states)}


def _band(ax, changes, end, t0, colours, label):
    for a, b, value in segments(changes, end):
        colour = colours.get(value, UNKNOWN_COLOUR) if value is not None else UNKNOWN_COLOUR
        ax.axvspan(a - t0, b - t0, color=colour, lw=0)
    ax.set_yticks([])
    ax.tick_params(axis="x", bottom=False)
    ax.set_ylabel(label, rotation=0, ha="right", va="center", fontsize=8)


def plot_belief(record, path, states_of=None):
    """One episode: the true phase and the MAP state as bands, the commanded controller as a
    band coloured by the state it belongs to, the disturbances as shaded spans with short
    labels, and the belief of each state below, one colour per state in every panel."""
    plt = _pyplot()
    tl = record["timeline"]
    states = tl["states"]
    if not tl["belief"]:
        return None
    if states_of is None:
        try:
            states_of = controller_states(record["task"])
        except (OSError, ValueError):  # no task file here: controllers uncoloured
            states_of = {}
    colours = state_colours(states)
    colours_of_controller = {c: colours.get(s, UNKNOWN_COLOUR) for c, s in states_of.items()}
    colours_of_controller[HOLD_CONTROLLER] = HOLD_COLOUR
    phase_to_state = TRUE_PHASE_TO_STATE.get(record["task"], {})
    t = [row[0] for row in tl["belief"]]
    t0 = t[0]
    end = episode_end(record)
    fig, axes = plt.subplots(
        5,
        1,
        figsize=(9.5, 5.2),
        dpi=110,
        sharex=True,
        gridspec_kw={"height_ratios": [0.45, 0.45, 0.45, 0.5, 4.0], "hspace": 0.08},
    )
    ax_truth, ax_map, ax_ctrl, ax_events, ax = axes
    truth = true_states(record, phase_to_state)
    _band(ax_truth, truth, end, t0, colours, "true phase")
    _band(ax_map, tl["map_state"], end, t0, colours, "MAP state")
    _band(
        ax_ctrl,
        [[tc, name] for tc, name, *_seq in tl["controller"]],
        end,
        t0,
        colours_of_controller,
        "controller",
    )
    for i, s in enumerate(states):
        ax.plot([x - t0 for x in t], [row[1][i] for row in tl["belief"]], color=colours[s], lw=1.2)
    for side in ("top", "right", "bottom", "left"):
        ax_events.spines[side].set_visible(False)
    ax_events.set_yticks([])
    ax_events.tick_params(axis="x", bottom=False)
    # labels on up to three levels, so that events close together do not print over each
    # other: a label goes on the highest level whose previous label has ended
    levels = 3
    ax_events.set_ylim(0, levels)
    char = (end - t0) * 0.06 / (0.7 * fig.get_figwidth())  # a 7 pt character, in seconds
    label_end = [-math.inf] * levels
    for start, stop, label in disturbance_spans(record):
        x = start - t0
        for a in (ax_events, ax):  # not over the bands: it would read as another colour
            if stop > start:
                a.axvspan(x, stop - t0, color="k", alpha=0.18, lw=0)
            else:
                a.axvline(x, color="k", lw=0.8, ls=":")
        free = [k for k in range(levels - 1, -1, -1) if label_end[k] < x]
        level = free[0] if free else min(range(levels), key=label_end.__getitem__)
        label_end[level] = x + char * (len(label) + 1)
        # a label that would run past the end is written to the left of its line
        right = x + char * (len(label) + 1) > end - t0
        ax_events.text(
            x,
            level + 0.5,
            label + " " if right else " " + label,
            fontsize=7,
            va="center",
            ha="right" if right else "left",
            clip_on=False,
        )
    ax.set_ylabel("belief")
    ax.set_xlabel("simulated time (s)")
    ax.set_ylim(0, 1.02)
    ax.set_xlim(0, end - t0)
    handles = [plt.Rectangle((0, 0), 1, 1, color=colours[s]) for s in states]
    labels = list(states)
    handles += [
        plt.Rectangle((0, 0), 1, 1, color=HOLD_COLOUR),
        plt.Rectangle((0, 0), 1, 1, color="k", alpha=0.18),
    ]
    labels += ["hold (controller)", "disturbance\n(dotted: an instant)"]
    fig.legend(handles, labels, fontsize=7, loc="center left", bbox_to_anchor=(0.82, 0.45))
    outcome = "success" if record["outcome"]["success"] else "failure"
    ax_truth.set_title(
        f"{record['task']} · {record['method']} · {record['condition']} · seed {record['seed']}"
        f" · {outcome}",
        fontsize=9,
    )
    fig.subplots_adjust(left=0.11, right=0.81, top=0.94, bottom=0.1)
    return _save(fig, path)
