"""What `belief_top` shows, as plain text lines (pure: no ROS, no terminal).

A bar per task state with its probability, the MAP and the selected state, the controller the
supervisor selected and the one the controller node runs (or why it holds), the inputs the
supervisor lists as stale, the operator's mode (pinned, paused, waiting for ~confirm, and who
asked), and the last controller switches. The node (belief_top.py) feeds it
messages and draws its lines on the terminal.
"""

from __future__ import annotations

import collections
import math
from dataclasses import dataclass, field

from online_behavior_selection.supervisor.operator import describe

SWITCHES_KEPT = 8


@dataclass
class Switch:
    t: float
    sequence: int
    state: str
    controller: str
    reason: str = ""


@dataclass
class BeliefView:
    task: str = ""
    method: str = ""
    states: list = field(default_factory=list)
    probabilities: list = field(default_factory=list)
    map_state: str = ""
    selected: str = ""  # the Belief's active_controller: the supervisor's selection
    stale_inputs: list = field(default_factory=list)
    autonomy: str = ""
    operator_mode: str = ""  # '' | pinned | paused | waiting
    operator_state: str = ""
    operator_source: str = ""
    belief_t: float | None = None
    beliefs: int = 0
    running: str = ""  # what the controller node runs, from its ControllerState
    holding: bool = False
    hold_reason: str = ""
    state_t: float | None = None
    switches: collections.deque = field(
        default_factory=lambda: collections.deque(maxlen=SWITCHES_KEPT)
    )
    _last_sequence: int | None = None

    def on_belief(self, t, task, method, states, probabilities, map_state, selected, stale):
        self.task, self.method = task, method
        self.states, self.probabilities = list(states), [float(p) for p in probabilities]
        self.map_state, self.selected, self.stale_inputs = map_state, selected, list(stale)
        self.belief_t = t
        self.beliefs += 1

    def on_operator(self, autonomy, mode, state, source):
        """The Belief's operator fields (the supervisor's pin / pause / confirm state)."""
        self.autonomy, self.operator_mode = autonomy, mode
        self.operator_state, self.operator_source = state, source

    def on_command(self, t, sequence, state, controller, reason=""):
        """A ControllerCommand: a new sequence is a switch (the steady repeats are not)."""
        if sequence == self._last_sequence:
            return
        self._last_sequence = sequence
        self.switches.appendleft(Switch(t, int(sequence), state, controller, reason))

    def on_controller_state(self, t, running, holding, reason):
        self.running, self.holding, self.hold_reason, self.state_t = running, holding, reason, t

    def operator_line(self) -> str:
        what = describe(self.operator_mode, self.operator_state, self.operator_source)
        return f"operator: {what or 'none'}   autonomy {self.autonomy or 'full'}"

    def lines(self, width: int = 80, now: float | None = None) -> list[str]:
        width = max(40, width)
        out = []
        head = f"belief_top  task {self.task or '?'}  method {self.method or '?'}"
        if self.belief_t is not None:
            head += f"  t {self.belief_t:.3f} s  beliefs {self.beliefs}"
        out.append(head[:width])
        if not self.states:
            out.append("waiting for /supervisor/belief ...")
            return out
        name_w = min(max(len(s) for s in self.states), 28)
        bar_w = max(10, width - name_w - 14)
        for name, p in zip(self.states, self.probabilities, strict=False):
            p = p if math.isfinite(p) else 0.0
            filled = round(max(0.0, min(1.0, p)) * bar_w)
            mark = "*" if name == self.map_state else " "
            out.append(
                f"{mark}{name[:name_w]:<{name_w}} |{'#' * filled}{'.' * (bar_w - filled)}| {p:5.3f}"
            )
        out.append(f"MAP {self.map_state}   selected {self.selected}"[:width])
        out.append(self.operator_line()[:width])
        if self.state_t is None:
            out.append("controller: no /controller/state yet")
        elif self.holding:
            out.append(f"controller: HOLD ({self.hold_reason})"[:width])
        else:
            out.append(f"controller: running {self.running}"[:width])
        stale = ", ".join(self.stale_inputs) if self.stale_inputs else "none"
        age = ""
        if now is not None and self.belief_t is not None and 0.0 <= now - self.belief_t < 1e5:
            age = f"   last belief {now - self.belief_t:.1f} s ago"  # same clock only
        out.append(f"stale inputs: {stale}{age}"[:width])
        out.append("last switches:")
        if not self.switches:
            out.append("  none yet")
        for s in self.switches:
            what = f"hold ({s.reason})" if s.controller == "hold" else f"{s.controller} [{s.state}]"
            out.append(f"  {s.t:9.3f} s  #{s.sequence:<5d} {what}"[:width])
        return out
