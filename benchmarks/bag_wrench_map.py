#!/usr/bin/env python3
"""Figures of one recorded episode bag (no ROS; rosbags): the processed wrench and the MAP state.

  benchmarks/bag_wrench_map.py EPISODE.bag [--window 2.0]

Prints, per window of simulated time: the std and mean of the supervisor's processed force
(/supervisor/wrench, Fx Fy Fz), how many times the MAP state changed (/supervisor/belief), and the
true phase (/sim/ground_truth/phase) at the window's middle; then per true phase the mean and
std of the whole processed wrench. Bags from `python -m online_behavior_selection.evaluation.episode
... --bag` have all three topics. Run with the package's interpreter (`source tools/env.sh`).
"""

import argparse
import bisect
import collections
import pathlib

import numpy as np
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

MSG_DIR = pathlib.Path(__file__).resolve().parents[1] / "msg"


def _stamp(msg):
    return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9


def read(bag):
    """(wrench rows [t, Fx, Fy, Fz, Tx, Ty, Tz], MAP changes [(t, state)], phases [(t, phase)])."""
    store = get_typestore(Stores.ROS1_NOETIC)
    store.register(
        get_types_from_msg(
            (MSG_DIR / "Belief.msg").read_text(), "online_behavior_selection/msg/Belief"
        )
    )
    wrench, map_changes, phases = [], [], []
    with AnyReader([pathlib.Path(bag)], default_typestore=store) as reader:
        for conn, t, raw in reader.messages():
            if conn.topic == "/supervisor/wrench":
                m = reader.deserialize(raw, conn.msgtype)
                f, tq = m.wrench.force, m.wrench.torque
                wrench.append([_stamp(m), f.x, f.y, f.z, tq.x, tq.y, tq.z])
            elif conn.topic == "/supervisor/belief":
                m = reader.deserialize(raw, conn.msgtype)
                if not map_changes or map_changes[-1][1] != m.map_state:
                    map_changes.append((_stamp(m), m.map_state))
            elif conn.topic == "/sim/ground_truth/phase":
                m = reader.deserialize(raw, conn.msgtype)
                if not phases or phases[-1][1] != m.data:
                    phases.append((t * 1e-9, m.data))
    if not wrench or not phases:
        raise SystemExit(f"{bag}: needs /supervisor/wrench and /sim/ground_truth/phase")
    return np.array(wrench), map_changes, phases


def phase_at(phases, t):
    i = bisect.bisect_right([p[0] for p in phases], t) - 1
    return phases[max(i, 0)][1]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("bag")
    ap.add_argument("--window", type=float, default=2.0, help="s of simulated time")
    a = ap.parse_args()
    w, map_changes, phases = read(a.bag)
    t0 = w[0, 0]
    np.set_printoptions(precision=2, suppress=True)
    print("window_s  force_std(Fx Fy Fz)  force_mean(Fx Fy Fz)  MAP_changes  true_phase")
    for start in np.arange(0.0, w[-1, 0] - t0, a.window):
        sel = (w[:, 0] >= t0 + start) & (w[:, 0] < t0 + start + a.window)
        changes = sum(1 for t, _ in map_changes if t0 + start <= t < t0 + start + a.window)
        phase = phase_at(phases, t0 + start + a.window / 2)
        print(f"{start:8.0f}  {w[sel, 1:4].std(0)}  {w[sel, 1:4].mean(0)}  {changes:11d}  {phase}")
    labels = [phase_at(phases, t) for t in w[:, 0]]
    print("\ntrue phase: samples, wrench mean / std (Fx Fy Fz Tx Ty Tz)")
    for phase, n in collections.Counter(labels).items():
        sel = np.array([lab == phase for lab in labels])
        print(f"{phase:20s} {n:6d}  {w[sel, 1:].mean(0)} / {w[sel, 1:].std(0)}")


if __name__ == "__main__":
    main()
