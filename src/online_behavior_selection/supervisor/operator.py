"""What the person at the robot allows the selector to do: pin, pause, confirm. No ROS in it.

The filter keeps filtering and the selector keeps selecting whatever the operator does; the
gate only decides which state's controller runs, or that the arm holds:

- paused: HOLD (the hand kept as it is), whatever else is set, until `resume`;
- pinned: the pinned state's controller, whatever the belief says, until `release`;
- autonomy `confirm`: a selected state other than the one running starts a wait, holding,
  until `confirm`. The state proposed is the latest selection, even when the selection goes
  back to the state that ran: a belief that trades two states would otherwise stop and start
  the arm at every trade, so once it waits it waits for the operator. Unconfirmed for
  `confirm_timeout` s (sample time, from the start of the wait), the gate pauses, so the arm
  keeps holding and the operator must `resume` (and then confirm) to go on. The first state
  of a run is a change too: confirm mode asks before the arm first moves.

Every request names who asked; the status says it, for the Belief and the rviz view.
The safety envelope is the controller's and stays in force whatever is set here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

AUTONOMY_MODES = ("full", "confirm")


def describe(mode: str, state: str, source: str) -> str:
    """The operator's mode as the views show it ('' when the supervisor decides alone)."""
    if mode == "pinned":
        return f"PINNED to {state} (by {source})"
    if mode == "paused":
        return f"PAUSED (by {source})"
    if mode == "waiting":
        return f"WAITING for ~confirm of {state}"
    return ""


@dataclass(frozen=True)
class Gated:
    """The gate's verdict for one update."""

    run_index: int | None  # the state whose controller runs; None = HOLD
    hold_reason: str  # why it holds ('' when a controller runs)
    mode: str  # '' (autonomous) | pinned | paused | waiting
    state: str  # pinned: the pinned state; waiting: the state proposed
    source: str  # who asked for the mode


class OperatorGate:
    def __init__(self, state_names, autonomy: str = "full", confirm_timeout: float = 30.0):
        self.state_names = list(state_names)
        self.pinned = None  # state index
        self.paused = False
        self.source = ""  # who set the current pin or pause
        self.approved = None  # confirm mode: the state allowed to run
        self.proposed = None  # confirm mode: the selected state waiting for ~confirm
        self._waiting_since = None
        self._last_selected = None
        self.autonomy = "full"
        self.confirm_timeout = 30.0
        self.configure(autonomy, confirm_timeout)

    # -- configuration ------------------------------------------------------------------------
    def configure(self, autonomy: str, confirm_timeout: float) -> None:
        if autonomy not in AUTONOMY_MODES:
            raise ValueError(f"autonomy must be one of {list(AUTONOMY_MODES)}, got {autonomy!r}")
        if not (math.isfinite(confirm_timeout) and confirm_timeout > 0.0):
            raise ValueError(f"confirm_timeout must be > 0 s, got {confirm_timeout!r}")
        if autonomy == "full":
            self.proposed = self._waiting_since = None
        elif self.autonomy == "full":
            # entering confirm mode: what runs now stays approved; the next change asks
            self.approved = self._last_selected
        self.autonomy = autonomy
        self.confirm_timeout = float(confirm_timeout)

    # -- requests (each returns (success, message)) -------------------------------------------
    def _index(self, state: str):
        try:
            return self.state_names.index(state)
        except ValueError:
            return None

    def pin(self, state: str, who: str):
        i = self._index(state)
        if i is None:
            return False, f"no state {state!r}; states: {', '.join(self.state_names)}"
        self.pinned, self.source = i, who
        self.proposed = self._waiting_since = None
        return True, f"pinned to {state} by {who}" + (" (still paused)" if self.paused else "")

    def release(self, who: str):
        if self.pinned is None:
            return False, "not pinned"
        state = self.state_names[self.pinned]
        # what ran while pinned was the operator's choice: in confirm mode it stays approved
        self.approved, self.pinned = self.pinned, None
        self.source = who if self.paused else ""
        return True, f"released {state} by {who}; the belief selects again"

    def pause(self, who: str):
        self.paused, self.source = True, who
        self.proposed = self._waiting_since = None
        return True, f"paused by {who}: holding"

    def resume(self, who: str):
        if not self.paused:
            return False, "not paused"
        self.paused = False
        self.source = who if self.pinned is not None else ""
        return True, f"resumed by {who}"

    def confirm(self, state: str, who: str):
        if self.proposed is None:
            return False, "nothing waits for confirmation"
        proposed = self.state_names[self.proposed]
        if state and state != proposed:
            return False, f"the state proposed is {proposed}, not {state}"
        self.approved, self.source = self.proposed, who
        self.proposed = self._waiting_since = None
        return True, f"{proposed} confirmed by {who}"

    # -- every update -------------------------------------------------------------------------
    def gate(self, selected: int, stamp: float) -> Gated:
        """Which state's controller runs after the selector chose `selected` at `stamp` (s)."""
        self._last_selected = selected
        if self.paused:
            return Gated(None, f"paused by {self.source}", "paused", "", self.source)
        if self.pinned is not None:
            state = self.state_names[self.pinned]
            return Gated(self.pinned, "", "pinned", state, self.source)
        if self.autonomy == "full" or (self.proposed is None and selected == self.approved):
            self.approved = selected
            self.proposed = self._waiting_since = None
            return Gated(selected, "", "", "", "")
        if self.proposed is None:
            self._waiting_since = stamp
        self.proposed = selected
        state = self.state_names[selected]
        if stamp - self._waiting_since >= self.confirm_timeout:
            self.pause(f"confirm timeout ({self.confirm_timeout:g} s for {state})")
            return Gated(None, f"paused by {self.source}", "paused", "", self.source)
        return Gated(None, f"waiting for ~confirm of {state}", "waiting", state, "supervisor")
