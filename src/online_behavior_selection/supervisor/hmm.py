"""Discrete HMM forward filter in log space (paper eqs. 1-2).

predict: bel_bar(x_t) = sum_j A[i, j] bel(x_{t-1} = j)   (A[i, j] = p(x_t = i | x_{t-1} = j))
update:  bel(x_t) = eta * p(z_t | x_t) * bel_bar(x_t), once per modality with evidence.

Invariant: the belief is always a normalised, finite distribution. A modality whose
log-likelihoods are all -inf (or NaN) carries no usable evidence and is skipped rather than
allowed to destroy the belief.
"""

from __future__ import annotations

import numpy as np

# Likelihoods below exp(-LOG_LIKELIHOOD_FLOOR) relative to the best state are clipped: a
# single outlier sample must not drive a state's probability to exactly 0 (it could then only
# return through the transition mass, and float underflow would make that mass 0 as well).
LOG_LIKELIHOOD_FLOOR = 700.0


def transition_matrix(n_states: int, self_probability: float = 0.95) -> np.ndarray:
    """Column-stochastic A with `self_probability` on the diagonal, the rest spread evenly."""
    if n_states < 1:
        raise ValueError(f"n_states must be >= 1, got {n_states}")
    if not 0.0 < self_probability <= 1.0:
        raise ValueError(f"self_probability must be in (0, 1], got {self_probability}")
    if n_states == 1:
        return np.ones((1, 1))
    off = (1.0 - self_probability) / (n_states - 1)
    A = np.full((n_states, n_states), off)
    np.fill_diagonal(A, self_probability)
    return A


def validate_transition_matrix(A: np.ndarray, n_states: int) -> np.ndarray:
    """Return A as float array or raise ValueError saying what is wrong with it."""
    A = np.asarray(A, dtype=float)
    if A.shape != (n_states, n_states):
        raise ValueError(f"shape {A.shape}, expected ({n_states}, {n_states})")
    if not np.all(np.isfinite(A)) or np.any(A < 0):
        raise ValueError("entries must be finite and >= 0")
    sums = A.sum(axis=0)
    if not np.allclose(sums, 1.0, atol=1e-9):
        raise ValueError(f"columns must sum to 1 (A[i, j] = p(i | j)), got sums {sums.tolist()}")
    return A


def _logsumexp(x: np.ndarray, axis=None) -> np.ndarray:
    m = np.max(x, axis=axis, keepdims=True)
    m = np.where(np.isfinite(m), m, 0.0)
    s = np.log(np.sum(np.exp(x - m), axis=axis, keepdims=True)) + m
    return np.squeeze(s, axis=axis) if axis is not None else s.item()


def usable_evidence(log_likelihood) -> np.ndarray | None:
    """Clean one modality's per-state log-likelihoods; None if they carry no evidence.

    NaN counts as "no evidence for that state" only if every entry is NaN; a mix of NaN and
    numbers is treated as -inf for the NaN entries (that state is not supported by the model).
    """
    if log_likelihood is None:
        return None
    ll = np.array(log_likelihood, dtype=float)
    if ll.ndim != 1 or ll.size == 0 or np.all(np.isnan(ll)):
        return None
    ll = np.where(np.isnan(ll), -np.inf, ll)
    if np.all(ll == -np.inf):
        return None
    # +inf means "overwhelmingly likely"; bound everything so that differences stay finite
    ll = np.clip(ll, -1e300, 1e300)
    return np.maximum(ll - np.max(ll), -LOG_LIKELIHOOD_FLOOR)


class HmmFilter:
    """Forward filter over K states, holding log bel(x_t)."""

    def __init__(self, A: np.ndarray, initial: np.ndarray | None = None):
        self._log_A = None
        self.set_transition(A)
        k = self._log_A.shape[0]
        self._initial = np.full(k, 1.0 / k) if initial is None else np.asarray(initial, float)
        if self._initial.shape != (k,) or np.any(self._initial < 0) or self._initial.sum() <= 0:
            raise ValueError(f"initial belief must be {k} non-negative numbers with a positive sum")
        self.reset()

    def set_transition(self, A: np.ndarray) -> None:
        """Replace A (live retuning); the belief is kept, the next predict uses the new A."""
        A = np.asarray(A, dtype=float)
        k = A.shape[0] if self._log_A is None else self.n_states
        with np.errstate(divide="ignore"):  # a zero entry is a transition that cannot happen
            self._log_A = np.log(validate_transition_matrix(A, k))

    @property
    def n_states(self) -> int:
        return self._log_A.shape[0]

    def reset(self) -> None:
        with np.errstate(divide="ignore"):
            self._log_bel = np.log(self._initial / self._initial.sum())

    @property
    def log_belief(self) -> np.ndarray:
        return self._log_bel.copy()

    @property
    def belief(self) -> np.ndarray:
        p = np.exp(self._log_bel - _logsumexp(self._log_bel))
        return p / p.sum()

    def predict(self) -> None:
        # log sum_j A[i, j] bel[j], row-wise over j
        self._log_bel = _logsumexp(self._log_A + self._log_bel[np.newaxis, :], axis=1)
        self._normalise()

    def update(self, log_likelihood) -> bool:
        """Apply one modality's evidence. Returns False (belief unchanged) if it had none."""
        ll = usable_evidence(log_likelihood)
        if ll is None:
            return False
        if ll.shape != self._log_bel.shape:
            raise ValueError(f"{ll.size} log-likelihoods for {self.n_states} states")
        posterior = self._log_bel + ll
        if not np.any(np.isfinite(posterior)):
            # Evidence only for states the belief has ruled out entirely: ignore it.
            return False
        self._log_bel = posterior
        self._normalise()
        return True

    def step(self, *log_likelihoods) -> np.ndarray:
        """predict, then update with each modality in turn; returns the belief."""
        self.predict()
        for ll in log_likelihoods:
            self.update(ll)
        return self.belief

    def _normalise(self) -> None:
        self._log_bel = self._log_bel - _logsumexp(self._log_bel)
