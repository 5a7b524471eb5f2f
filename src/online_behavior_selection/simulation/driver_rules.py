"""The streaming semantics of Barrett's wam_node as a pure class (DESIGN.md §3).

- A joint velocity stream is switched on by its first message, whose data is ignored.
- When no command has arrived for 0.3 s the driver holds the current joint position and the
  stream is off again (so the next message is again a "first" one).
- Commands of the wrong length or with NaN/Inf are ignored and counted, never applied.
- joint_move / go_home move at a bounded speed to a target and hold it; hold_joint_pos(false)
  releases the arm to gravity compensation only.

The world asks `reference(t, q)` every physics step for (q_ref, qd_ref, free), and `streaming`
for which of the driver's servos tracks it.
"""

import math

import numpy as np

STREAM_TIMEOUT = 0.3  # s, wam_node's jnt_vel watchdog


class DriverRules:
    def __init__(self, n_joints, velocity_limit, move_speed, q_initial):
        self.n = n_joints
        self.velocity_limit = velocity_limit
        self.move_speed = move_speed
        self.mode = "hold"  # hold | stream | move | free
        self.q_hold = np.array(q_initial, float)
        self.velocity = np.zeros(n_joints)
        self.last_command_time = -math.inf
        self.move_from = None
        self.move_to = None
        self.move_start = 0.0
        self.move_duration = 0.0
        self.counts = {"bad_length": 0, "not_finite": 0, "clamped": 0, "first_ignored": 0}

    # -- inputs ---------------------------------------------------------------------------
    def validate(self, values):
        """None if acceptable, else the reason (counted)."""
        if len(values) != self.n:
            self.counts["bad_length"] += 1
            return f"expected {self.n} values, got {len(values)}"
        if not all(math.isfinite(v) for v in values):
            self.counts["not_finite"] += 1
            return "contains NaN or Inf"
        return None

    def joint_velocity(self, t, q, velocities):
        """A /wam/jnt_vel_cmd message at sim time t; returns None or why it was refused."""
        why = self.validate(velocities)
        if why:
            return why
        self.last_command_time = t
        if self.mode != "stream":
            # first message of the mode: switch on, keep holding where we are
            self.counts["first_ignored"] += 1
            self.mode = "stream"
            self.q_hold = np.array(q, float)
            self.velocity[:] = 0.0
            return None
        v = np.array(velocities, float)
        clamped = np.clip(v, -self.velocity_limit, self.velocity_limit)
        if np.any(clamped != v):
            self.counts["clamped"] += 1
        self.velocity = clamped
        return None

    def joint_move(self, t, q, target):
        why = self.validate(target)
        if why:
            return why
        self.mode = "move"
        self.move_from = np.array(q, float)
        self.move_to = np.array(target, float)
        self.move_start = t
        span = float(np.max(np.abs(self.move_to - self.move_from)))
        self.move_duration = max(span / self.move_speed, 1e-6)
        return None

    def hold(self, q, hold):
        """/wam/hold_joint_pos: True holds the current position, False releases the arm."""
        self.mode = "hold" if hold else "free"
        self.q_hold = np.array(q, float)
        self.velocity[:] = 0.0

    # -- output to the servo --------------------------------------------------------------
    def reference(self, t, q, dt):
        """(q_ref, qd_ref, free) for the step starting at time t."""
        if self.mode == "stream":
            if t - self.last_command_time > STREAM_TIMEOUT:
                self.mode = "hold"
                self.q_hold = np.array(q, float)
                self.velocity[:] = 0.0
            else:
                self.q_hold = self.q_hold + self.velocity * dt
                return self.q_hold.copy(), self.velocity.copy(), False
        if self.mode == "move":
            s = min((t - self.move_start) / self.move_duration, 1.0)
            # smooth (cosine) profile from start to target
            blend = 0.5 - 0.5 * math.cos(math.pi * s)
            rate = 0.5 * math.pi * math.sin(math.pi * s) / self.move_duration
            q_ref = self.move_from + blend * (self.move_to - self.move_from)
            qd_ref = rate * (self.move_to - self.move_from)
            if s >= 1.0:
                self.mode = "hold"
                self.q_hold = self.move_to.copy()
            return q_ref, qd_ref, False
        if self.mode == "free":
            return np.array(q, float), np.zeros(self.n), True
        return self.q_hold.copy(), np.zeros(self.n), False

    @property
    def moving(self):
        return self.mode == "move"

    @property
    def streaming(self):
        """A velocity stream drives the arm (the real driver's velocity loop, not its hold)."""
        return self.mode == "stream"
