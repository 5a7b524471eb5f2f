"""Each state's FT Gaussian from its labelled samples, and how well fitted models (or the
recorded supervisor) name the samples."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...common.bags import messages, open_bag, stamp_seconds
from ..ft_model import GaussianFtModel
from .labels import NO_RULES, LabelRules, fit_labels
from .recordings import LabelledWrenches

DEFAULT_MIN_STD = (0.1, 0.1, 0.1, 0.01, 0.01, 0.01)  # N, N, N, N m, N m, N m


@dataclass
class StateFit:
    name: str
    samples: int
    mean: np.ndarray
    covariance: np.ndarray  # as shipped: diagonal or full, floored

    @property
    def std(self) -> np.ndarray:
        return np.sqrt(np.diag(self.covariance))


def fit_states(
    recordings,
    state_names,
    covariance="diagonal",
    rules: LabelRules = NO_RULES,
    min_std=DEFAULT_MIN_STD,
) -> tuple[list, dict]:
    """([StateFit] for the states with samples, {state: samples} of all states).

    Pools the samples of every recording by their fit_labels() (and the states of a
    `rules.pool` group together). covariance "diagonal": per-axis variances; "full": the sample
    covariance. Either way each axis's std is floored at `min_std` (full: the floor is added to
    the diagonal where the variance falls short, which keeps the matrix positive definite)."""
    if covariance not in ("diagonal", "full"):
        raise ValueError(f"covariance must be diagonal or full, got {covariance!r}")
    floor = np.asarray(min_std, dtype=float).reshape(6) ** 2
    group_of = {name: (name,) for name in state_names}
    for group in rules.pool:
        for name in group:
            group_of[name] = tuple(group)
    pooled = {name: [] for name in state_names}
    for rec in recordings:
        labels = fit_labels(rec, rules)
        for name in state_names:
            mask = np.array([lab == name for lab in labels], dtype=bool)
            if mask.any():
                pooled[name].append(rec.wrenches[mask])
    counts = {name: int(sum(len(x) for x in pooled[name])) for name in state_names}
    fits = []
    for name in state_names:
        samples = [x for member in group_of[name] for x in pooled.get(member, [])]
        n = int(sum(len(x) for x in samples))
        if n < 2:
            continue
        x = np.vstack(samples)
        mean = x.mean(axis=0)
        if covariance == "diagonal":
            cov = np.diag(np.maximum(x.var(axis=0, ddof=1), floor))
        else:
            cov = np.cov(x, rowvar=False)
            cov = 0.5 * (cov + cov.T)
            cov[np.diag_indices(6)] += np.maximum(floor - np.diag(cov), 0.0)
        fits.append(StateFit(name, n, mean, cov))
    return fits, counts


def ft_confusion(recordings, fits, rules: LabelRules = NO_RULES) -> dict:
    """{fit label: {state whose fitted model is the most likely: samples}}: how well the fitted
    models alone name each sample (no filter, no vision; pooled states name their group)."""
    model = GaussianFtModel(
        np.stack([f.mean for f in fits]), np.stack([f.covariance for f in fits])
    )
    names = [f.name for f in fits]
    out = {}
    for rec in recordings:
        for lab, w in zip(fit_labels(rec, rules), rec.wrenches, strict=True):
            if lab is None:
                continue
            best = names[int(np.argmax(model.log_likelihood(w)))]
            out.setdefault(lab, {}).setdefault(best, 0)
            out[lab][best] += 1
    return out


def recorded_map_agreement(
    rec: LabelledWrenches, rules: LabelRules, belief_topic="/supervisor/belief"
):
    """The MAP state the recorded supervisor published (its Belief, at each sample's stamp)
    against the true phase and against the fit labels, per sample (500 Hz, so time-weighted):
    {"truth": fraction, "labels": fraction, "map_changes": n, "samples": n}; None if the bag
    has no Belief. The MAP of a sample is the last Belief at or before its stamp."""
    stamps, states = [], []
    with open_bag(rec.bag) as reader:
        for _topic, _t, msg in messages(reader, [belief_topic]):
            stamps.append(stamp_seconds(msg))
            states.append(msg.map_state)
    if not stamps:
        return None
    idx = np.searchsorted(np.asarray(stamps), rec.stamps + 1e-6, side="right") - 1
    valid = idx >= 0
    maps = [states[i] if ok else None for i, ok in zip(idx, valid, strict=True)]
    labels = fit_labels(
        rec, LabelRules(rules.above, rules.relabel, rules.lead, rules.persist)
    )  # every sample, none left out
    n = int(valid.sum())
    truth_hits = sum(1 for m, s, ok in zip(maps, rec.states, valid, strict=True) if ok and m == s)
    label_hits = sum(1 for m, s, ok in zip(maps, labels, valid, strict=True) if ok and m == s)
    changes = sum(1 for a, b in zip(states, states[1:], strict=False) if a != b)
    return {
        "truth": truth_hits / n if n else None,
        "labels": label_hits / n if n else None,
        "map_changes": changes,
        "samples": n,
    }
