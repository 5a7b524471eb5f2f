"""FT preprocessing: tare, tool gravity compensation, shift to the tool origin, low-pass.

The raw reading is the load the tool applies to the sensor (doc/interfaces.md): in static
equilibrium reading = F_env + m g + bias, in the sensor frame. With the tool pose R (sensor axes
= tool axes) the weight in the sensor frame is f_g(R) = m R^T g and its torque c x f_g. Taring
at pose R0 without contact gives bias = reading0 - w_g(R0), hence
    F_env = reading - reading0 + w_g(R0) - w_g(R).
The torque is then moved from the sensor origin to the tool origin r: tau_tool = tau - r x F.
"""

from __future__ import annotations

import math

import numpy as np

GRAVITY_BASE = np.array([0.0, 0.0, -9.81])  # wam/base_link z is up


class WrenchPreprocessor:
    def __init__(
        self,
        tool_mass: float = 0.0,
        tool_com=(0.0, 0.0, 0.0),
        sensor_to_tool=(0.0, 0.0, 0.0),
        lowpass_cutoff_hz: float = 0.0,
        tare_samples: int = 50,
        max_abs_reading: float = 1000.0,
    ):
        if tool_mass < 0 or not math.isfinite(tool_mass):
            raise ValueError(f"tool_mass must be >= 0, got {tool_mass}")
        if lowpass_cutoff_hz < 0 or not math.isfinite(lowpass_cutoff_hz):
            raise ValueError(f"lowpass_cutoff_hz must be >= 0, got {lowpass_cutoff_hz}")
        if tare_samples < 1:
            raise ValueError(f"tare_samples must be >= 1, got {tare_samples}")
        self.tool_mass = float(tool_mass)
        self.tool_com = np.asarray(tool_com, dtype=float).reshape(3)
        self.sensor_to_tool = np.asarray(sensor_to_tool, dtype=float).reshape(3)
        self.lowpass_cutoff_hz = float(lowpass_cutoff_hz)
        self.tare_samples = int(tare_samples)
        # Physically impossible readings (a sensor fault, a corrupt message) are rejected, not
        # filtered: wam_node's FT saturates at 99.99 N, an ATI Gamma at 130 N / 10 N*m.
        if not max_abs_reading > 0 or not math.isfinite(max_abs_reading):
            raise ValueError(f"max_abs_reading must be > 0, got {max_abs_reading}")
        self.max_abs_reading = float(max_abs_reading)
        self.last_rejection = None
        self.request_tare()

    @classmethod
    def from_params(cls, p) -> WrenchPreprocessor:
        """As the supervisor's parameters (params.SupervisorParams) configure it."""
        return cls(
            p.tool_mass,
            p.tool_com,
            p.sensor_to_tool,
            p.lowpass_cutoff_hz,
            p.tare_samples,
            p.ft_max_abs_reading,
        )

    # -- tare ---------------------------------------------------------------------------------
    def request_tare(self) -> None:
        """Start (re-)taring: the next `tare_samples` samples are averaged."""
        self._tare_sum = np.zeros(6)
        self._tare_weight_sum = np.zeros(6)
        self._tare_count = 0
        self._offset = None
        self._filtered = None
        self._last_stamp = None

    @property
    def tared(self) -> bool:
        return self._offset is not None

    def gravity_wrench(self, R_base_tool: np.ndarray) -> np.ndarray:
        f = self.tool_mass * (R_base_tool.T @ GRAVITY_BASE)
        return np.concatenate([f, np.cross(self.tool_com, f)])

    # -- processing ---------------------------------------------------------------------------
    def check_reading(self, raw) -> str | None:
        """Why a raw reading cannot be used, or None if it can."""
        raw = np.asarray(raw, dtype=float).reshape(6)
        if not np.all(np.isfinite(raw)):
            return f"non-finite reading {raw.tolist()}"
        if np.max(np.abs(raw)) > self.max_abs_reading:
            return f"reading beyond +-{self.max_abs_reading:g}: {raw.tolist()}"
        return None

    def process(self, raw, R_base_tool: np.ndarray, stamp: float):
        """Return the environment's wrench on the tool at the tool origin, or None while taring
        (or if the sample is not finite, which is then not used for anything)."""
        raw = np.asarray(raw, dtype=float).reshape(6)
        self.last_rejection = self.check_reading(raw)
        if self.last_rejection is None and not np.all(np.isfinite(R_base_tool)):
            self.last_rejection = "non-finite tool orientation"
        if self.last_rejection is not None:
            return None
        w_g = self.gravity_wrench(R_base_tool)
        if self._offset is None:
            self._tare_sum += raw
            self._tare_weight_sum += w_g
            self._tare_count += 1
            if self._tare_count >= self.tare_samples:
                # offset = mean(reading0 - w_g(R0)) : the sensor bias
                self._offset = (self._tare_sum - self._tare_weight_sum) / self._tare_count
            return None
        env = raw - self._offset - w_g
        env[3:] = env[3:] - np.cross(self.sensor_to_tool, env[:3])
        return self._lowpass(env, stamp)

    def _lowpass(self, w: np.ndarray, stamp: float) -> np.ndarray:
        if self.lowpass_cutoff_hz <= 0.0 or self._filtered is None or self._last_stamp is None:
            self._filtered, self._last_stamp = w, stamp
            return w
        dt = stamp - self._last_stamp
        self._last_stamp = stamp
        if dt <= 0.0:  # repeated or reordered stamp: keep the filter state
            return self._filtered
        tau = 1.0 / (2.0 * math.pi * self.lowpass_cutoff_hz)
        alpha = dt / (dt + tau)
        self._filtered = self._filtered + alpha * (w - self._filtered)
        return self._filtered


class CycleAverager:
    """Groups processed wrench samples into filter cycles of `period` seconds (sample stamps).

    The FT sensor runs at 500 Hz, but A_ii = 0.95 says the state "changes slowly" only per
    filter update: at 500 Hz it would mean a prior dwell of 40 ms, and the 25 Hz low-passed
    samples are far from independent, so one sample's few nats would decide the MAP. One update
    per cycle, on the mean of that cycle's samples, keeps both meanings. period 0: every sample
    is a cycle. `add` returns the cycle's mean when the sample closes it, else None.
    """

    def __init__(self, period: float):
        if not period >= 0 or not math.isfinite(period):
            raise ValueError(f"cycle period must be >= 0, got {period}")
        self.period = float(period)
        self.reset()

    def reset(self) -> None:
        self._sum = np.zeros(6)
        self._count = 0
        self._close_at = None  # stamp that closes the current cycle; cycles tile time

    def add(self, wrench, stamp: float):
        if self.period == 0.0:
            return np.asarray(wrench, dtype=float)
        if self._close_at is None or stamp < self._close_at - 2 * self.period:
            self.reset()  # first sample, or the clock went back (bag loop, sim reset)
            self._close_at = stamp + self.period
        self._sum += wrench
        self._count += 1
        if stamp < self._close_at - 1e-6:  # tolerance: stamps are rounded to nanoseconds
            return None
        mean = self._sum / self._count
        self._sum = np.zeros(6)
        self._count = 0
        # the next boundary on the same grid, or a new grid after a gap of more than a cycle
        self._close_at += self.period
        if stamp >= self._close_at:
            self._close_at = stamp + self.period
        return mean
