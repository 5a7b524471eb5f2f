"""The safety envelope and its monitor (pure: no rospy; the node is safety/node.py).

The monitor sees what the arm was told and what it did: commanded joint velocities, measured
joint positions, the measured tool pose and the compensated contact wrench. A violation is one
entry into a state outside the envelope (a sample stream staying outside counts once), per kind:

  joint_velocity  a commanded joint velocity above max_joint_velocity, or a non-finite command
  tool_speed      the tool origin moved faster than max_tool_speed (over tool_speed_window)
  contact_force   |F| above max_contact_force for longer than contact_force_grace
  workspace       the tool origin outside the workspace box (base frame)
  joint_limit     a measured joint closer than joint_limit_margin to its URDF limit

An entry of a measured kind (tool_speed, workspace, joint_limit) that begins while the
compensated wrench is above external_force, or within external_settle_time after it last was,
is counted apart as *external*: a person or an obstacle pushing the hand moved the arm, which
no command can prevent (a 30 N push alone drives the tool at 0.6 m/s on the simulator's servo
and 0.9 m/s on libbarrett's velocity loop). It is still recorded and reported, but it is not a
violation of the envelope the robot enforces. The decision uses only the wrist sensor, so it
works on the WAM as in the simulator; a push the sensor cannot see (on a link before the wrist)
stays a violation. Commanded joint velocities and the contact force are never excused.
"""

from __future__ import annotations

import collections
import math
from dataclasses import dataclass, field

import numpy as np

from online_behavior_selection.common.config_check import Checker, load_yaml

KINDS = ("joint_velocity", "tool_speed", "contact_force", "workspace", "joint_limit")
# measured motion that a force on the hand can cause; see the module text
EXTERNAL_KINDS = ("tool_speed", "workspace", "joint_limit")
# s: an entry is external also when the force shows this soon after it began (the compensated
# wrench lags a push's motion by about 35 ms: the sensor's filter and the supervisor's taring)
EXTERNAL_LOOKAHEAD_S = 0.1

# A tool position farther than this from the base frame's origin on any axis is a bad message,
# not a pose of a 1 m arm; kept finite so a speed or distance from it cannot overflow to inf.
MAX_TOOL_COORDINATE_M = 100.0


@dataclass(frozen=True)
class Envelope:
    max_joint_velocity: float
    max_tool_speed: float
    tool_speed_window: float
    max_contact_force: float
    contact_force_grace: float
    joint_limit_margin: float
    workspace_min: tuple
    workspace_max: tuple
    external_force: float = math.inf  # N; inf: nothing is ever counted as external
    external_settle_time: float = 0.0  # s


def load_envelope(path) -> Envelope:
    """Read and validate config/safety.yaml; ConfigError names file, key and value."""
    c = Checker(str(path), load_yaml(path))
    ws = c.section("workspace")
    lo = ws.vector("min", 3, -10.0, 10.0)
    hi = ws.vector("max", 3, -10.0, 10.0)
    if not all(a < b for a, b in zip(lo, hi, strict=True)):
        ws.fail("max", hi, f"must be above workspace.min {lo} on every axis")
    ws.finish()
    env = Envelope(
        max_joint_velocity=c.number("max_joint_velocity", 1e-3, 10.0),
        max_tool_speed=c.number("max_tool_speed", 1e-3, 10.0),
        tool_speed_window=c.number("tool_speed_window", 1e-3, 1.0),
        max_contact_force=c.number("max_contact_force", 1.0, 2000.0),
        contact_force_grace=c.number("contact_force_grace", 0.0, 10.0),
        joint_limit_margin=c.number("joint_limit_margin", 0.0, 0.5),
        workspace_min=tuple(lo),
        workspace_max=tuple(hi),
        external_force=c.number("external_force", 1.0, 2000.0),
        external_settle_time=c.number("external_settle_time", 0.0, 10.0),
    )
    if env.external_force >= env.max_contact_force:
        c.fail(
            "external_force",
            env.external_force,
            f"must be below max_contact_force {env.max_contact_force}",
        )
    c.finish()
    return env


@dataclass
class JointLimits:
    names: list
    lower: np.ndarray
    upper: np.ndarray


def joint_limits_from_urdf(urdf_xml: str, names) -> JointLimits:
    """Position limits of the named joints from a URDF document; ValueError names what is wrong."""
    import xml.etree.ElementTree as ET

    try:
        root = ET.fromstring(urdf_xml)
    except ET.ParseError as exc:
        raise ValueError(f"robot description is not valid XML ({exc})") from None
    found = {}
    for joint in root.iter("joint"):
        limit = joint.find("limit")
        if limit is not None and joint.get("type") in ("revolute", "prismatic"):
            found[joint.get("name")] = (float(limit.get("lower")), float(limit.get("upper")))
    missing = [n for n in names if n not in found]
    if missing:
        raise ValueError(f"robot description has no position limits for joints {missing}")
    return JointLimits(
        list(names),
        np.array([found[n][0] for n in names]),
        np.array([found[n][1] for n in names]),
    )


@dataclass
class Violation:
    kind: str
    t: float
    text: str
    value: float = 0.0  # the largest excess while it lasted
    decided: bool = False  # whether it is known to be external or a violation
    external: bool = False  # a force on the hand was moving the arm (module text)


@dataclass
class SafetyMonitor:
    """Feed samples with their time (s, one clock); read counts, events and the worst values.

    An entry of a measured kind is decided external or not external_lookahead after it began
    (the wrist wrench lags the motion it causes by a few tens of ms); until then it counts as a
    violation, so an entry never decided (the run ended first) stays one.
    """

    envelope: Envelope
    limits: JointLimits
    counts: dict = field(default_factory=lambda: dict.fromkeys(KINDS, 0))
    events: list = field(default_factory=list)  # Violation, most recent last (bounded)
    # entries that began under an external force (module text): not violations, still counted
    external: dict = field(default_factory=lambda: dict.fromkeys(EXTERNAL_KINDS, 0))
    external_events: list = field(default_factory=list)  # Violation, most recent last (bounded)
    # the largest value seen at all (violating or not): how close a run came to each limit;
    # joint_limit: margin minus the smallest room left (negative = never inside the margin)
    peak: dict = field(default_factory=lambda: dict.fromkeys(KINDS, -math.inf))
    rejected: dict = field(
        default_factory=lambda: {"command": 0, "joint_states": 0, "pose": 0, "wrench": 0}
    )
    max_events: int = 200

    def __post_init__(self):
        self._inside = dict.fromkeys(KINDS, True)
        self._entry = dict.fromkeys(KINDS)  # the Violation now lasting, per kind
        self._undecided = []  # entries of measured kinds not yet decided external or not
        self._decided = []  # entries decided since the last take_decided() (for the node)
        self._worst_decided = dict.fromkeys(KINDS, 0.0)  # of the entries decided violations
        self._now = -math.inf  # the latest sample time of any stream
        self._poses = collections.deque()  # (t, position)
        self._force_over_since = None
        self._external_runs = collections.deque()  # [first, last] times |F| > external_force

    @property
    def total(self) -> int:
        return sum(self.counts.values())

    @property
    def worst(self) -> dict:
        """The largest excess per kind of the violations, undecided entries included."""
        worst = dict(self._worst_decided)
        for u in self._undecided:
            worst[u.kind] = max(worst[u.kind], u.value)
        return worst

    @property
    def external_total(self) -> int:
        return sum(self.external.values())

    def take_decided(self) -> list:
        """Violations and external entries decided since the last call, oldest first."""
        out, self._decided = self._decided, []
        return out

    def _external_near(self, t):
        """The last time |F| was above external_force in [t - settle, t + lookahead], or None."""
        lo = t - self.envelope.external_settle_time
        hi = t + EXTERNAL_LOOKAHEAD_S
        hits = [min(last, hi) for first, last in self._external_runs if first <= hi and last >= lo]
        return max(hits) if hits else None

    def _advance(self, t):
        """Decide the entries whose lookahead has passed by t (any stream's sample time)."""
        restarted = t < self._now - 1.0  # time went back (a new episode, a bag loop)
        self._now = t if restarted else max(self._now, t)
        while self._undecided and (
            restarted or self._now - self._undecided[0].t >= EXTERNAL_LOOKAHEAD_S
        ):  # after a restart every entry of the old timeline is decided now
            v = self._undecided.pop(0)
            v.decided = True
            near = self._external_near(v.t)
            if near is not None:
                self.counts[v.kind] -= 1
                self.events = [e for e in self.events if e is not v]
                self.external[v.kind] += 1
                v.external = True
                when = (
                    f"{v.t - near:.2f} s before"
                    if near <= v.t
                    else f"{near - v.t:.2f} s after it began"
                )
                v.text += f"; a force above {self.envelope.external_force} N on the hand {when}"
                self.external_events.append(v)
                del self.external_events[: -self.max_events]
            else:
                self._worst_decided[v.kind] = max(self._worst_decided[v.kind], v.value)
            self._decided.append(v)

    def _set(self, kind, ok, t, text, value):
        self.peak[kind] = max(self.peak[kind], value)
        if not ok:
            entry = self._entry[kind]
            if self._inside[kind]:
                entry = Violation(kind, t, text, value)
                self._entry[kind] = entry
                self.counts[kind] += 1  # a violation until decided external
                self.events.append(entry)
                del self.events[: -self.max_events]
                if kind in EXTERNAL_KINDS:
                    self._undecided.append(entry)
                else:
                    entry.decided = True
                    self._decided.append(entry)
            entry.value = max(entry.value, value)
            # an undecided entry's value reaches worst through the property; an external one never
            if entry.decided and not entry.external:
                self._worst_decided[kind] = max(self._worst_decided[kind], value)
        self._inside[kind] = ok
        self._advance(t)

    def on_command(self, t, velocities) -> None:
        v = np.asarray(velocities, dtype=float)
        if v.ndim != 1 or v.size != self.limits.lower.size:
            self.rejected["command"] += 1  # the driver ignores it too; not motion
            return
        if not np.all(np.isfinite(v)):
            # a violation, counted; its value is the finite part's peak, so that worst and peak
            # stay finite in the records (JSON without inf) and on /diagnostics
            finite = np.abs(v[np.isfinite(v)])
            value = float(np.max(finite)) if finite.size else 0.0
            self._set("joint_velocity", False, t, "non-finite joint velocity command", value)
            return
        peak = float(np.max(np.abs(v)))
        joint = int(np.argmax(np.abs(v)))
        self._set(
            "joint_velocity",
            peak <= self.envelope.max_joint_velocity,
            t,
            f"joint {self.limits.names[joint]} commanded {peak:.3f} rad/s "
            f"(limit {self.envelope.max_joint_velocity})",
            peak,
        )

    def on_joint_positions(self, t, names, positions) -> None:
        if len(names) != len(positions):
            self.rejected["joint_states"] += 1
            return
        by_name = dict(zip(names, positions, strict=True))
        if any(n not in by_name for n in self.limits.names):
            self.rejected["joint_states"] += 1
            return
        q = np.array([by_name[n] for n in self.limits.names], dtype=float)
        if not np.all(np.isfinite(q)):
            self.rejected["joint_states"] += 1
            return
        room = np.minimum(q - self.limits.lower, self.limits.upper - q)
        i = int(np.argmin(room))
        m = self.envelope.joint_limit_margin
        self._set(
            "joint_limit",
            room[i] >= m,
            t,
            f"joint {self.limits.names[i]} at {q[i]:.3f} rad, {room[i]:.3f} rad from its limit "
            f"(margin {m})",
            m - room[i],
        )

    def on_tool_position(self, t, position) -> None:
        p = np.asarray(position, dtype=float)
        if p.shape != (3,) or not np.all(np.abs(p) <= MAX_TOOL_COORDINATE_M):  # NaN too
            self.rejected["pose"] += 1
            return
        lo, hi = np.array(self.envelope.workspace_min), np.array(self.envelope.workspace_max)
        outside = float(np.max(np.maximum(lo - p, p - hi)))
        self._set(
            "workspace",
            outside <= 0.0,
            t,
            f"tool at {np.round(p, 3).tolist()} m, {outside:.3f} m outside the workspace box",
            outside,
        )
        if self._poses and t <= self._poses[-1][0]:
            if t < self._poses[-1][0]:
                self._poses.clear()  # time went back (a new episode or a bag loop)
            else:
                return
        self._poses.append((t, p))
        window = self.envelope.tool_speed_window
        while len(self._poses) > 2 and t - self._poses[1][0] >= window:
            self._poses.popleft()
        t0, p0 = self._poses[0]
        if t - t0 >= window:
            speed = float(np.linalg.norm(p - p0) / (t - t0))
            self._set(
                "tool_speed",
                speed <= self.envelope.max_tool_speed,
                t,
                f"tool moved at {speed:.3f} m/s (limit {self.envelope.max_tool_speed})",
                speed,
            )

    def on_wrench(self, t, force) -> None:
        f = np.asarray(force, dtype=float)
        if f.shape != (3,) or not np.all(np.isfinite(f)):
            self.rejected["wrench"] += 1
            return
        magnitude = float(np.linalg.norm(f))
        if magnitude > self.envelope.external_force:
            runs = self._external_runs
            if runs and runs[-1][0] - 1.0 <= t <= runs[-1][1] + 0.05:  # one run, 500 Hz samples
                runs[-1][1] = max(runs[-1][1], t)
            else:
                if runs and t < runs[-1][0] - 1.0:
                    runs.clear()  # time went back
                runs.append([t, t])
            while len(runs) > 50:
                runs.popleft()
        if magnitude <= self.envelope.max_contact_force:
            self._force_over_since = None
            self._set("contact_force", True, t, "", magnitude)
            return
        if self._force_over_since is None or t < self._force_over_since:
            self._force_over_since = t
        held = t - self._force_over_since
        self._set(
            "contact_force",
            held <= self.envelope.contact_force_grace,
            t,
            f"contact force {magnitude:.1f} N above {self.envelope.max_contact_force} N for "
            f"{held:.2f} s (grace {self.envelope.contact_force_grace} s)",
            magnitude,
        )
