"""Layout of the belief as labelled bars (pure; the node turns these into a MarkerArray)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from online_behavior_selection.supervisor.operator import describe


@dataclass(frozen=True)
class Bar:
    label: str
    probability: float
    x: float  # bar centre along the row, metres
    height: float
    highlighted: bool


def layout_bars(states, probabilities, map_state, width=0.08, gap=0.04, max_height=0.5):
    """One bar per state, left to right in task-file order; heights proportional to p."""
    p = np.nan_to_num(np.asarray(probabilities, dtype=float), nan=0.0)
    p = np.clip(p, 0.0, 1.0)
    bars = []
    for i, (s, pi) in enumerate(zip(states, p, strict=True)):
        bars.append(
            Bar(s, float(pi), i * (width + gap), max(1e-3, pi * max_height), s == map_state)
        )
    return bars


def title_text(belief) -> str:
    """The line above the bars: task, method, MAP, what runs, stale inputs, the operator."""
    b = belief
    stale = f"  stale: {', '.join(b.stale_inputs)}" if b.stale_inputs else ""
    operator = describe(b.operator_mode, b.operator_state, b.operator_source)
    confirm = "  [confirm mode]" if b.autonomy == "confirm" else ""
    head = f"{b.task} [{b.method}]  MAP: {b.map_state}  ->  {b.active_controller}{stale}"
    return head + (f"\n{operator}" if operator else "") + confirm
