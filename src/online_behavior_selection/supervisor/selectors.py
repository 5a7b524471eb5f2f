"""Which state's controller runs: the reactive MAP selector and the paper's linear baseline."""

from __future__ import annotations

import numpy as np


def combined_log_likelihood(ft_ll, vision_ll) -> np.ndarray:
    """log of the Hadamard product of the modalities' likelihoods; a missing modality is 1.

    NaN entries mean "no evidence from this modality this step" and contribute log 1 = 0.
    """
    ft = np.nan_to_num(np.asarray(ft_ll, dtype=float), nan=0.0, neginf=-np.inf)
    vis = np.nan_to_num(np.asarray(vision_ll, dtype=float), nan=0.0, neginf=-np.inf)
    return ft + vis


class ReactiveSelector:
    """The MAP state of the filtered belief, every update (the paper's method).

    Optional hysteresis, off by default as in the paper: a new state must beat the current one
    by `margin` in probability and the current one must have run for `min_dwell` seconds.
    """

    name = "reactive"

    def __init__(self, n_states: int, margin: float = 0.0, min_dwell: float = 0.0):
        self.n_states = n_states
        self.configure(margin=margin, min_dwell=min_dwell)
        self.reset()

    def configure(self, margin: float = 0.0, min_dwell: float = 0.0, **_other) -> None:
        """Set the hysteresis; the current state and its dwell are kept (live retuning)."""
        if not 0.0 <= margin < 1.0:
            raise ValueError(f"margin must be in [0, 1), got {margin}")
        if min_dwell < 0.0:
            raise ValueError(f"min_dwell must be >= 0, got {min_dwell}")
        self.margin = margin
        self.min_dwell = min_dwell

    def reset(self) -> None:
        self.current = None
        self._since = None

    def select(self, belief, ft_ll, vision_ll, stamp: float) -> int:
        best = int(np.argmax(belief))
        if self.current is None:
            self.current, self._since = best, stamp
        elif best != self.current:
            beats = belief[best] > belief[self.current] + self.margin
            dwelt = stamp - self._since >= self.min_dwell
            if beats and dwelt:
                self.current, self._since = best, stamp
        return self.current


class LinearSelector:
    """The paper's baseline: a sequential hybrid automaton over the task file's state order.

    It starts at the first node and advances to the next node when that node's combined
    (FT x vision) likelihood exceeds the current node's; it never goes back. It does not use the
    filtered belief. `confirmations` > 1 requires that many consecutive comparisons to advance
    (1 = the paper's rule); a comparison in which the two nodes are equally likely (states that
    share an FT model, compared in an update without an image) neither counts nor breaks the
    run.

    `window` (s): what one comparison is made on. 0 compares every update's own likelihoods:
    one 500 Hz FT sample, with an image only in the updates that got one. A window > 0 compares,
    once per window of sample time, the mean FT log-likelihood of its updates plus the mean
    vision log-likelihood of its images: one FT and one vision measurement's worth of evidence,
    as in the paper's per-step Hadamard product, over a span in which both modalities report
    (the camera runs at 30 Hz). Windows tile time on the update stamps.
    """

    name = "linear"

    def __init__(self, n_states: int, confirmations: int = 1, window: float = 0.0):
        self.n_states = n_states
        self.window = None
        self.configure(confirmations=confirmations, window=window)
        self.reset()

    def configure(self, confirmations: int = 1, window: float = 0.0, **_other) -> None:
        """Set the advance rule; the current node is kept (live retuning). A new window size
        starts a new window: evidence summed for the old size is not compared on the new."""
        if confirmations < 1:
            raise ValueError(f"confirmations must be >= 1, got {confirmations}")
        if not window >= 0.0 or not np.isfinite(window):
            raise ValueError(f"window must be >= 0, got {window}")
        self.confirmations = confirmations
        if self.window is not None and float(window) != self.window:
            self._clear_window()
            self._close_at = None
        self.window = float(window)

    def reset(self) -> None:
        self.current = 0
        self._streak = 0
        self._clear_window()
        self._close_at = None

    def _clear_window(self) -> None:
        self._ft_sum = np.zeros(self.n_states)
        self._vis_sum = np.zeros(self.n_states)
        self._n_ft = self._n_vis = 0

    def _windowed(self, ft_ll, vision_ll, stamp: float):
        """The window's (ft, vision) mean log-likelihoods when `stamp` closes it, else None."""
        if self._close_at is None or stamp < self._close_at - 2 * self.window:
            self._clear_window()  # the first update, or the clock went back (bag loop)
            self._close_at = stamp + self.window
        ft, vis = np.asarray(ft_ll, dtype=float), np.asarray(vision_ll, dtype=float)
        if not np.all(np.isnan(ft)):
            self._ft_sum += np.nan_to_num(ft, nan=0.0)
            self._n_ft += 1
        if not np.all(np.isnan(vis)):
            self._vis_sum += np.nan_to_num(vis, nan=0.0)
            self._n_vis += 1
        if stamp < self._close_at - 1e-6:
            return None
        nan = np.full(self.n_states, np.nan)
        ft_mean = self._ft_sum / self._n_ft if self._n_ft else nan
        vis_mean = self._vis_sum / self._n_vis if self._n_vis else nan
        self._clear_window()
        self._close_at += self.window
        if stamp >= self._close_at:  # a gap of more than a window: a new grid
            self._close_at = stamp + self.window
        return ft_mean, vis_mean

    def select(self, belief, ft_ll, vision_ll, stamp: float) -> int:
        if self.current + 1 >= self.n_states:
            return self.current
        if self.window > 0.0:
            evidence = self._windowed(ft_ll, vision_ll, stamp)
            if evidence is None:
                return self.current
            ft_ll, vision_ll = evidence
        ll = combined_log_likelihood(ft_ll, vision_ll)
        nxt, cur = ll[self.current + 1], ll[self.current]
        has_evidence = not (np.all(np.isnan(ft_ll)) and np.all(np.isnan(vision_ll)))
        if has_evidence and nxt > cur:
            self._streak += 1
            if self._streak >= self.confirmations:
                self.current += 1
                self._streak = 0
        elif not has_evidence or nxt != cur:
            self._streak = 0
        # nxt == cur: nothing told the two nodes apart (states that share an FT model, in an
        # update without an image); the streak neither grows nor ends
        return self.current


def make_selector(method: str, n_states: int, **options):
    if method == "reactive":
        return ReactiveSelector(
            n_states, margin=options.get("margin", 0.0), min_dwell=options.get("min_dwell", 0.0)
        )
    if method == "linear":
        return LinearSelector(
            n_states,
            confirmations=options.get("confirmations", 1),
            window=options.get("window", 0.0),
        )
    raise ValueError(f"unknown method {method!r}; known: reactive, linear")
