"""Judging one episode from the simulator's ground truth (pure; the ROS glue is in episode.py).

Success: drawer opening - the drawer open to at least `success_fraction` (0.9) of its
travel; ball grasping - a ball counts as removed once lifted above the drawer's rim (the
simulator reports which balls are out; distinct balls ever out are counted, so a ball carried
out and then dropped back still counts, and two balls out at once count twice). The timeline
keeps only changes, so records stay small.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field


@dataclass
class EpisodeLimits:
    sim_timeout_s: float
    success_fraction: float = 0.9
    drawer_travel_m: float = 0.30
    balls_total: int = 3
    settle_s: float = 1.0  # keep running this long after success (e.g. a ball still in hand)


@dataclass
class EpisodeMonitor:
    task: str
    limits: EpisodeLimits
    start_t: float | None = None
    last_t: float = 0.0
    map_timeline: list = field(default_factory=list)  # [t, state]
    controller_timeline: list = field(default_factory=list)  # [t, controller, sequence]
    true_phase_timeline: list = field(default_factory=list)  # [t, phase]
    disturbances: list = field(default_factory=list)  # [t, text]
    belief_trace: list = field(default_factory=list)  # [t, [p...]] at most every trace_dt
    states: list = field(default_factory=list)
    trace_dt: float = 0.05
    drawer_opening_m: float = 0.0
    max_drawer_opening_m: float = 0.0
    balls_removed: int = 0
    removed_ball_ids: set = field(default_factory=set)  # balls ever out of the drawer
    success_t: float | None = None
    holds: int = 0
    # fault analysis (evaluation/reliability.py): changes only
    # [t, holding, reason kind, controller, full reason] at each change of the first three
    controller_state_timeline: list = field(default_factory=list)
    stale_timeline: list = field(default_factory=list)  # [t, [stale inputs]] from the belief
    # the controller's command stream: [t, "ticking"|"stopped"]; "stopped" at the last tick
    # before a gap. Lockstep ticks are stamped exactly (one per joint state, 2 ms apart).
    tick_timeline: list = field(default_factory=list)
    tick_gap_s: float = 0.003  # > 1.5 periods without a tick (2 ms apart) = the stream stopped
    _last_tick_t: float | None = None

    def _tick(self, t):
        if self.start_t is None:
            self.start_t = t
        self.last_t = max(self.last_t, t)

    def on_belief(self, t, states, probabilities, map_state):
        self._tick(t)
        if not self.states:
            self.states = list(states)
        if not self.map_timeline or self.map_timeline[-1][1] != map_state:
            self.map_timeline.append([round(t, 4), map_state])
        if not self.belief_trace or t - self.belief_trace[-1][0] >= self.trace_dt:
            self.belief_trace.append([round(t, 4), [round(float(p), 4) for p in probabilities]])

    def on_command(self, t, controller, sequence, is_hold):
        self._tick(t)
        if not self.controller_timeline or self.controller_timeline[-1][1] != controller:
            self.controller_timeline.append([round(t, 4), controller, int(sequence)])
            self.holds += int(is_hold)

    def on_controller_state(self, t, holding, reason, controller=""):
        self._tick(t)
        kind = reason.split(" (")[0]  # "wrench stale (0.102 s old)" -> "wrench stale"
        row = self.controller_state_timeline[-1] if self.controller_state_timeline else None
        if row is None or row[1:4] != [bool(holding), kind, controller]:
            self.controller_state_timeline.append(
                [round(t, 4), bool(holding), kind, controller, reason]
            )

    def on_stale_inputs(self, t, stale):
        stale = sorted(stale)
        if not self.stale_timeline or self.stale_timeline[-1][1] != stale:
            self.stale_timeline.append([round(t, 4), stale])

    def on_controller_tick(self, t):
        last = self._last_tick_t
        if last is not None and t <= last:
            return  # a repeated or late ack
        if last is None or t - last > self.tick_gap_s:
            if last is not None:
                self.tick_timeline.append([round(last, 4), "stopped"])
            self.tick_timeline.append([round(t, 4), "ticking"])
        self._last_tick_t = t

    def on_true_phase(self, t, phase):
        self._tick(t)
        if not self.true_phase_timeline or self.true_phase_timeline[-1][1] != phase:
            self.true_phase_timeline.append([round(t, 4), phase])

    def on_disturbance(self, t, text):
        self._tick(t)
        self.disturbances.append([round(t, 4), text])

    def on_drawer_opening(self, t, metres):
        self._tick(t)
        if math.isfinite(metres):
            self.drawer_opening_m = metres
            self.max_drawer_opening_m = max(self.max_drawer_opening_m, metres)
        self._check_success(t)

    def on_balls_removed(self, t, count):
        self._tick(t)
        self.balls_removed = max(self.balls_removed, int(count))
        self._check_success(t)

    def on_balls_removed_ids(self, t, ids):
        self._tick(t)
        self.removed_ball_ids.update(int(i) for i in ids)
        self.balls_removed = max(self.balls_removed, len(self.removed_ball_ids))
        self._check_success(t)

    def success(self) -> bool:
        if self.task == "drawer_opening":
            return (
                self.max_drawer_opening_m
                >= self.limits.success_fraction * self.limits.drawer_travel_m
            )
        return self.balls_removed >= 1

    def _check_success(self, t):
        done = (
            self.success()
            if self.task == "drawer_opening"
            else self.balls_removed >= self.limits.balls_total
        )
        if done and self.success_t is None:
            self.success_t = t

    def finished(self) -> bool:
        if self.start_t is None:
            return False
        if self.success_t is not None and self.last_t - self.success_t >= self.limits.settle_s:
            return True
        return self.last_t - self.start_t >= self.limits.sim_timeout_s

    def outcome(self) -> dict:
        out = {
            "success": self.success(),
            "sim_duration_s": round(self.last_t - (self.start_t or 0.0), 3),
            "success_time_s": None
            if self.success_t is None
            else round(self.success_t - (self.start_t or 0.0), 3),
            "controller_switches": max(0, len(self.controller_timeline) - 1),
            "holds": self.holds,
        }
        if self.task == "drawer_opening":
            out["drawer_opening_m"] = round(self.drawer_opening_m, 4)
            out["max_drawer_opening_m"] = round(self.max_drawer_opening_m, 4)
            out["drawer_travel_m"] = self.limits.drawer_travel_m
        else:
            out["balls_removed"] = self.balls_removed
            out["removed_ball_ids"] = sorted(self.removed_ball_ids)
            out["balls_total"] = self.limits.balls_total
        return out

    def timelines(self) -> dict:
        return {
            "states": self.states,
            "map_state": self.map_timeline,
            "controller": self.controller_timeline,
            "true_phase": self.true_phase_timeline,
            "disturbances": self.disturbances,
            "belief": self.belief_trace,
            "controller_state": self.controller_state_timeline,
            "stale_inputs": self.stale_timeline,
            "controller_ticks": self.tick_timeline,
        }
