"""Scoring a replayed belief against the recorded true phase (pure; used by the bag rostests).

Both inputs are step functions of time given as [(t, label), ...] sorted by t: the label holds
from its t until the next entry's t. Figures:
- agreement: the share of the scored interval during which the estimate equals the truth;
- recognition delay of a phase: from the start of its first true segment that lasts at least
  `min_duration` until the estimate first equals it (inf if never).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


def _changes(timeline):
    """Keep only entries whose label differs from the previous one."""
    out = []
    for t, label in timeline:
        if not out or out[-1][1] != label:
            out.append((float(t), label))
    return out


def label_at(timeline, t):
    """The label holding at time t (None before the first entry)."""
    current = None
    for ti, label in timeline:
        if ti > t:
            break
        current = label
    return current


def segments(timeline, end):
    """[(start, stop, label)] of a step function up to `end`."""
    tl = _changes(timeline)
    return [
        (t, tl[i + 1][0] if i + 1 < len(tl) else end, label)
        for i, (t, label) in enumerate(tl)
        if (tl[i + 1][0] if i + 1 < len(tl) else end) > t
    ]


def agreement(truth, estimate, start, end, lag=0.0, dt=0.01):
    """Share of [start, end] where the estimate's label equals the truth's; with lag > 0, where
    it equals the truth at some time in [t - lag, t] (the estimate may trail by up to lag s)."""
    if end <= start:
        return math.nan
    if lag > 0.0:
        return _lagged_agreement(truth, estimate, start, end, lag, dt)
    cuts = sorted({start, end, *(t for t, _ in truth), *(t for t, _ in estimate)})
    cuts = [c for c in cuts if start <= c <= end]
    same = 0.0
    for a, b in zip(cuts, cuts[1:], strict=False):
        mid = 0.5 * (a + b)
        if label_at(truth, mid) is not None and label_at(truth, mid) == label_at(estimate, mid):
            same += b - a
    return same / (end - start)


def _sample(timeline, times):
    tl = _changes(timeline)
    starts = np.array([t for t, _ in tl])
    labels = [label for _, label in tl]
    idx = np.searchsorted(starts, times, side="right") - 1
    return [labels[i] if i >= 0 else None for i in idx]


def _lagged_agreement(truth, estimate, start, end, lag, dt):
    times = np.arange(start, end, dt)
    est = _sample(estimate, times)
    k = int(round(lag / dt))
    tru = _sample(truth, np.arange(start - k * dt, end, dt))[: len(times) + k]
    hits = 0
    for i, e in enumerate(est):
        if e is not None and e in tru[i : i + k + 1]:
            hits += 1
    return hits / len(times)


def recognition_delays(truth, estimate, end, min_duration=0.0):
    """{phase: delay s} for every phase with a true segment of at least `min_duration` s."""
    delays = {}
    est = _changes(estimate)
    for a, b, phase in segments(truth, end):
        if phase in delays or b - a < min_duration:
            continue
        if label_at(est, a) == phase:
            delays[phase] = 0.0
            continue
        hits = [t for t, label in est if t >= a and label == phase]
        delays[phase] = hits[0] - a if hits else math.inf
    return delays


@dataclass(frozen=True)
class Verdict:
    agreement: float
    delays: dict
    failures: list

    @property
    def ok(self):
        return not self.failures


def judge(truth, estimate, start, end, min_agreement, max_delay, phases, min_duration=0.0, lag=0.0):
    """Compare the figures with the expectations; `phases` must each be recognised in time:
    a list (each within max_delay) or a {phase: its own max delay} mapping."""
    share = agreement(truth, estimate, start, end, lag)
    delays = recognition_delays(truth, estimate, end, min_duration)
    failures = []
    if not share >= min_agreement:
        failures.append(f"agreement {share:.3f} < expected {min_agreement:.3f}")
    limits = dict(phases) if isinstance(phases, dict) else dict.fromkeys(phases, max_delay)
    for phase, limit in limits.items():
        if phase not in delays:
            failures.append(f"true phase {phase!r} not in the bag for >= {min_duration} s")
        elif not delays[phase] <= float(limit):
            failures.append(f"phase {phase!r} recognised after {delays[phase]:.2f} s > {limit} s")
    return Verdict(share, delays, failures)


def backward_steps(estimate, order):
    """[(t, from, to)] where the estimate moves to an earlier state of `order` (labels not in
    `order`, e.g. None for a HOLD, are skipped): the linear selector must never do this."""
    rank = {s: i for i, s in enumerate(order)}
    out, prev = [], None
    for t, label in estimate:
        if label not in rank:
            continue
        if prev is not None and rank[label] < rank[prev]:
            out.append((t, prev, label))
        prev = label
    return out


@dataclass(frozen=True)
class ChangeCount:
    total: int  # label changes inside [start, end]
    per_s: float  # total over the span's length
    max_in_window: int  # the most changes inside any window of `window` s
    window_start: float  # where that window begins (math.nan without changes)


def count_changes(timeline, start, end, window=1.0):
    """How often a step function's label changes inside [start, end]: in total, per second and
    at most within any `window`-second interval [t, t + window) (so a burst of switching shows
    even when the span's mean is low). The first entry is a start, not a change.

    A change is a label that differs from the one given before it, in the order given: for
    Beliefs, the order they arrived, as the episode monitor counts them (a repeat of the last
    Belief carries a later stamp and its old label; sorted by stamp it would make changes that
    the supervisor never made). Their stamps may be out of order by a few ms, so the change
    times are sorted before they are windowed."""
    if end <= start or window <= 0.0:
        raise ValueError(
            f"count_changes: need end > start and window > 0 ({start}, {end}, {window})"
        )
    times = sorted(t for t, _ in _changes(timeline)[1:] if start <= t <= end)
    most, at, lo = 0, math.nan, 0
    for hi, t in enumerate(times):  # times is sorted: slide the window's left edge
        while times[lo] <= t - window:
            lo += 1
        if hi - lo + 1 > most:
            most, at = hi - lo + 1, times[lo]
    return ChangeCount(len(times), len(times) / (end - start), most, at)
