"""Tare, tool gravity compensation, torque shift to the tool origin, low-pass."""

import math

import numpy as np
import pytest

from online_behavior_selection.common.geometry import quaternion_to_matrix
from online_behavior_selection.supervisor.wrench_processing import (
    CycleAverager,
    WrenchPreprocessor,
)


def rot_x(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def sensor_reading(mass, com, R, env=None, bias=None):
    """What an ideal sensor reads: environment load + tool weight + bias (sensor frame)."""
    env = np.zeros(6) if env is None else env
    bias = np.zeros(6) if bias is None else bias
    f_g = mass * R.T @ np.array([0, 0, -9.81])
    return env + np.concatenate([f_g, np.cross(com, f_g)]) + bias


def test_gravity_compensated_after_reorientation():
    mass, com = 0.8, np.array([0.0, 0.01, 0.06])
    bias = np.array([1.0, -2.0, 0.5, 0.01, 0.02, -0.03])
    p = WrenchPreprocessor(mass, com, tare_samples=3)
    R0 = rot_x(0.3)
    for i in range(3):
        assert p.process(sensor_reading(mass, com, R0, bias=bias), R0, i * 0.002) is None
    assert p.tared
    R1 = rot_x(1.4)  # tool turned: the weight now loads other axes
    env = np.array([0, 0, -5.0, 0, 0, 0])
    out = p.process(sensor_reading(mass, com, R1, env, bias), R1, 0.01)
    assert np.allclose(out, env, atol=1e-9)


def test_torque_shifted_to_tool_origin():
    # a force Fx = -5 N applied 0.02 m ahead of the sensor along z gives Ty = -0.1 at the
    # sensor; at a tool origin 0.02 m ahead the torque is zero
    r = np.array([0.0, 0.0, 0.02])
    force = np.array([-5.0, 0, 0])
    at_sensor = np.concatenate([force, np.cross(r, force)])
    assert np.isclose(at_sensor[4], -0.1)
    p = WrenchPreprocessor(sensor_to_tool=r, tare_samples=1)
    p.process(np.zeros(6), np.eye(3), 0.0)
    assert np.allclose(p.process(at_sensor, np.eye(3), 0.002), [-5, 0, 0, 0, 0, 0])


def test_lowpass_reduces_chatter_and_keeps_mean():
    p = WrenchPreprocessor(lowpass_cutoff_hz=20.0, tare_samples=1)
    p.process(np.zeros(6), np.eye(3), 0.0)
    rng = np.random.default_rng(1)
    outs = []
    for i in range(1, 2001):
        raw = np.array([0, 0, -5 + 3.5 * math.sin(2 * math.pi * 170 * i * 0.002), 0, 0, 0])
        raw[2] += rng.normal(0, 0.5)
        outs.append(p.process(raw, np.eye(3), i * 0.002)[2])
    settled = np.array(outs[500:])
    assert abs(settled.mean() + 5) < 0.1
    assert settled.std() < 0.6


def test_retare_and_nonfinite():
    p = WrenchPreprocessor(tare_samples=1)
    p.process(np.ones(6), np.eye(3), 0.0)
    assert np.allclose(p.process(np.ones(6) * 3, np.eye(3), 0.002), 2)
    p.request_tare()
    assert not p.tared
    assert p.process(np.ones(6) * 3, np.eye(3), 0.004) is None
    assert np.allclose(p.process(np.ones(6) * 3, np.eye(3), 0.006), 0)
    assert p.process([np.nan, 0, 0, 0, 0, 0], np.eye(3), 0.008) is None


def test_quaternion():
    assert np.allclose(quaternion_to_matrix(0, 0, 0, 1), np.eye(3))
    s = math.sin(0.3 / 2)
    assert np.allclose(quaternion_to_matrix(s, 0, 0, math.cos(0.3 / 2)), rot_x(0.3))
    with pytest.raises(ValueError):
        quaternion_to_matrix(0, 0, 0, 0)


def test_rejects_bad_configuration():
    with pytest.raises(ValueError, match="tool_mass"):
        WrenchPreprocessor(tool_mass=-1)
    with pytest.raises(ValueError, match="tare_samples"):
        WrenchPreprocessor(tare_samples=0)


def test_impossible_readings_are_rejected_with_reason():
    p = WrenchPreprocessor(tare_samples=1, max_abs_reading=500.0)
    p.process(np.zeros(6), np.eye(3), 0.0)
    assert p.process([1e308, 0, 0, 0, 0, 0], np.eye(3), 0.002) is None
    assert "beyond" in p.last_rejection
    assert p.process([1.0, 0, 0, 0, 0, 0], np.eye(3), 0.004) is not None
    assert p.last_rejection is None


def feed(averager, samples, rate=500.0, t0=10.0):
    """(stamp, mean) of each cycle the samples close."""
    out = []
    for i, w in enumerate(samples):
        mean = averager.add(np.asarray(w, dtype=float), t0 + i / rate)
        if mean is not None:
            out.append((t0 + i / rate, mean))
    return out


def test_cycles_tile_time_at_the_filter_rate():
    # 2 s of 500 Hz samples into 30 Hz cycles: 60 cycles, not 500/18 = 27.8 per second
    cycles = feed(CycleAverager(1 / 30), [np.zeros(6)] * 1000)
    assert len(cycles) in (59, 60)
    gaps = np.diff([t for t, _ in cycles])
    assert np.all(np.abs(gaps - 1 / 30) < 0.0021)


def test_cycle_mean_is_the_mean_of_its_own_samples():
    # a step at sample 25: the first 10 ms cycle (samples 0-5) sees zeros only, the cycle
    # holding the step sees the fraction of samples after it, later cycles the full step
    samples = [np.zeros(6)] * 25 + [np.array([0, 0, -5.0, 0, 0, 0])] * 25
    cycles = feed(CycleAverager(0.01), samples)
    fz = [m[2] for _, m in cycles]
    assert fz[0] == 0.0
    assert fz[-1] == -5.0
    assert any(-5.0 < f < 0.0 for f in fz)  # the straddling cycle is a true average
    assert sorted(fz, reverse=True) == fz


def test_period_zero_is_one_update_per_sample():
    samples = [np.full(6, float(i)) for i in range(7)]
    cycles = feed(CycleAverager(0.0), samples)
    assert [m[0] for _, m in cycles] == list(range(7))


def test_a_gap_or_a_clock_reset_starts_a_new_grid():
    a = CycleAverager(0.1)
    assert a.add(np.ones(6), 0.0) is None
    assert a.add(np.ones(6), 0.1) is not None
    # 5 s of silence: the next sample opens a fresh cycle instead of closing a stale one
    assert a.add(np.full(6, 3.0), 5.0) is not None  # closes the grid point it passed
    assert a.add(np.full(6, 3.0), 5.05) is None
    np.testing.assert_allclose(a.add(np.full(6, 3.0), 5.1), 3.0)
    # bag loop: time goes back 5 s
    assert a.add(np.full(6, 7.0), 0.0) is None
    np.testing.assert_allclose(a.add(np.full(6, 7.0), 0.1), 7.0)


def test_bad_period_is_refused():
    for bad in (-0.1, math.nan, math.inf):
        with pytest.raises(ValueError, match="cycle period"):
            CycleAverager(bad)
