"""How the true phase becomes the state a sample is fitted to: the label rules, each stated
with the reason the truth and the task's states part there (doc/design_notes.md, Fitted FT
models)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .recordings import FORCE_NORM, LabelledWrenches


@dataclass(frozen=True)
class LabelRules:
    """How the true phase becomes the state a sample is fitted to (all empty: the true phase).

    Applied in this order:
    - above {state: (topic, value)}: a sample at which the last value on `topic` (a
      std_msgs/Float64 topic of the bag) is >= `value` is that state's, e.g. the drawer's
      drawer_open at the opening where the drawer stops; no later rule changes it.
    - relabel ((from, axis, op, bound, to), ...): a sample labelled `from` whose wrench
      component `axis` (0-5: Fx ... Tz; FORCE_NORM: |F|) is `op` ("<=" or ">=") `bound` is
      `to`'s (None: left out): a state the truth cannot mark but the wrench does, e.g. the
      drawer's fingers pressed on the bar by the blocked slide (Fx beyond what sliding on the
      plate reads) while the truth, which needs the grasp's inflation, still says contact.
    - lead {state: s}: the s seconds before each onset of the state's true phase count as the
      state (a truth that needs the state's own controller to have acted begins that late).
    - persist {state: (other, ...)}: once a sample is the state's, later samples of the other
      states stay the state's until one of any further state comes (a truth that chatters out
      of the state while the hand still does what the state means).
    - skip_after {disturbance kind: s}: the s seconds after each message on the disturbance
      topic that names the kind are left out (a push on the hand is no state's reading).
    - settle s: the first s seconds after every change of the label are left out.
    - pool ((state, ...), ...): the states of a group get one model, fitted to all their
      samples (states the sensor cannot tell apart, told apart by vision).
    """

    above: dict = field(default_factory=dict)
    relabel: tuple = ()
    lead: dict = field(default_factory=dict)
    persist: dict = field(default_factory=dict)
    skip_after: dict = field(default_factory=dict)
    settle: float = 0.0
    pool: tuple = ()

    def value_topics(self) -> tuple:
        return tuple(sorted({topic for topic, _ in self.above.values()}))


NO_RULES = LabelRules()  # every sample its true phase


def fit_labels(rec: LabelledWrenches, rules: LabelRules = NO_RULES) -> list:
    """Each sample's state for fitting, or None (left out); see LabelRules."""
    labels = list(rec.states)
    t = rec.stamps
    fixed = np.zeros(len(labels), dtype=bool)  # set by `above`: no later rule changes them
    for state, (topic, value) in rules.above.items():
        v = rec.values.get(topic)
        if v is None:
            raise ValueError(f"{rec.bag}: no values of {topic} read")
        for i in np.flatnonzero(v >= value):
            labels[i] = state
            fixed[i] = True
    dropped = np.zeros(len(labels), dtype=bool)  # relabelled to None: left out
    for source, axis, op, bound, target in rules.relabel:
        w = rec.wrenches.reshape(-1, 6)
        x = np.linalg.norm(w[:, :3], axis=1) if axis == FORCE_NORM else w[:, axis]
        hit = x <= bound if op == "<=" else x >= bound
        for i in np.flatnonzero(hit & ~fixed):
            if labels[i] == source:
                if target is None:
                    dropped[i] = True
                else:
                    labels[i] = target
    for state, seconds in rules.lead.items():
        for onset, name in rec.onsets:
            if name == state:
                for i in np.flatnonzero((t >= onset - seconds) & (t < onset) & ~fixed):
                    labels[i] = state
    for state, others in rules.persist.items():
        holding = False
        for i, lab in enumerate(labels):
            if lab == state:
                holding = True
            elif holding and lab in others and not fixed[i]:
                labels[i] = state
            else:
                holding = False
    keep = ~dropped
    for kind, seconds in rules.skip_after.items():
        for start, text in rec.disturbances:
            if kind in text:
                keep &= ~((t >= start) & (t <= start + seconds))
    if rules.settle > 0.0:
        last_change = -np.inf
        for i in range(len(labels)):
            if i and labels[i] != labels[i - 1]:
                last_change = t[i]
            if t[i] - last_change < rules.settle:
                keep[i] = False
    return [lab if k else None for lab, k in zip(labels, keep, strict=True)]
