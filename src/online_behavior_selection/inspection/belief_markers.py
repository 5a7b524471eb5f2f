"""Layout of the belief as labelled bars (pure; the node turns these into a MarkerArray)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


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
