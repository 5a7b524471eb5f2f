#!/usr/bin/env python3
"""Figures of one recorded episode bag (no ROS; rosbags): the processed wrench and the MAP state.

  benchmarks/bag_wrench_map.py EPISODE.bag [--window 2.0] [--trace T0 T1] [--poses STEP]

Prints, per window of simulated time: the std and mean of the supervisor's processed force
(/supervisor/wrench, Fx Fy Fz), how many times the MAP state changed (/supervisor/belief), and the
true phase (/sim/ground_truth/phase) at the window's middle; then per true phase the mean and
std of the whole processed wrench. With --trace, instead, every Belief between T0 and T1 s (from
the first wrench): MAP, probabilities and FT log-likelihoods, and the tool-frame velocity from
/wam/pose over the preceding 50 ms. With --poses, instead, every STEP s: the tool position and
the tool z axis (base frame, /wam/pose) and the true phase. Bags from
`python -m online_behavior_selection.evaluation.episode ... --bag` have all these topics. Run
with the package's interpreter (`source tools/env.sh`).
"""

import argparse
import bisect
import collections
import pathlib

import numpy as np
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from scipy.spatial.transform import Rotation

MSG_DIR = pathlib.Path(__file__).resolve().parents[1] / "msg"


def _stamp(msg):
    return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9


def read(bag):
    """(wrench rows [t, Fx, Fy, Fz, Tx, Ty, Tz], MAP changes [(t, state)], phases [(t, phase)],
    beliefs [(t, map_state, probabilities, ft_log_likelihood)], poses [(t, p, R)])."""
    store = get_typestore(Stores.ROS1_NOETIC)
    store.register(
        get_types_from_msg(
            (MSG_DIR / "Belief.msg").read_text(), "online_behavior_selection/msg/Belief"
        )
    )
    wrench, map_changes, phases, beliefs, poses = [], [], [], [], []
    with AnyReader([pathlib.Path(bag)], default_typestore=store) as reader:
        for conn, t, raw in reader.messages():
            if conn.topic == "/supervisor/wrench":
                m = reader.deserialize(raw, conn.msgtype)
                f, tq = m.wrench.force, m.wrench.torque
                wrench.append([_stamp(m), f.x, f.y, f.z, tq.x, tq.y, tq.z])
            elif conn.topic == "/supervisor/belief":
                m = reader.deserialize(raw, conn.msgtype)
                beliefs.append((_stamp(m), m.map_state, m.probabilities, m.ft_log_likelihood))
                if not map_changes or map_changes[-1][1] != m.map_state:
                    map_changes.append((_stamp(m), m.map_state))
            elif conn.topic == "/wam/pose":
                m = reader.deserialize(raw, conn.msgtype)
                p, q = m.pose.position, m.pose.orientation
                R = Rotation.from_quat([q.x, q.y, q.z, q.w]).as_matrix()
                poses.append((_stamp(m), np.array([p.x, p.y, p.z]), R))
            elif conn.topic == "/sim/ground_truth/phase":
                m = reader.deserialize(raw, conn.msgtype)
                if not phases or phases[-1][1] != m.data:
                    phases.append((t * 1e-9, m.data))
    if not wrench or not phases:
        raise SystemExit(f"{bag}: needs /supervisor/wrench and /sim/ground_truth/phase")
    return np.array(wrench), map_changes, phases, beliefs, poses


def phase_at(phases, t):
    i = bisect.bisect_right([p[0] for p in phases], t) - 1
    return phases[max(i, 0)][1]


def trace(beliefs, poses, t0, start, stop):
    """Each belief in [start, stop) s after t0, with the tool-frame velocity of the last 50 ms."""
    pose_t = [p[0] for p in poses]
    for t, map_state, probabilities, ft_ll in beliefs:
        if not start <= t - t0 < stop:
            continue
        v = np.full(3, np.nan)
        j = bisect.bisect_right(pose_t, t) - 1
        i = bisect.bisect_left(pose_t, t - 0.05)
        if 0 <= i < j:
            (ta, pa, _), (tb, pb, R) = poses[i], poses[j]
            v = R.T @ (pb - pa) / (tb - ta)
        print(
            f"{t - t0:7.3f} {map_state:20s} p {np.round(probabilities, 2)} "
            f"ft_ll {np.round(ft_ll, 1)} v_tool {np.round(1e3 * v, 1)} mm/s"
        )


def print_poses(poses, phases, t0, step):
    """The tool pose every step s after t0: position and z axis (base frame), true phase."""
    pose_t = [p[0] for p in poses]
    for s in np.arange(0.0, pose_t[-1] - t0, step):
        _, p, R = poses[min(bisect.bisect_left(pose_t, t0 + s), len(poses) - 1)]
        print(
            f"{s:7.1f} p {np.round(p, 3)} z_tool {np.round(R[:, 2], 2)} "
            f"phase {phase_at(phases, t0 + s)}"
        )


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("bag")
    ap.add_argument("--window", type=float, default=2.0, help="s of simulated time")
    ap.add_argument("--trace", type=float, nargs=2, metavar=("T0", "T1"), help="s from start")
    ap.add_argument("--poses", type=float, metavar="STEP", help="s between printed tool poses")
    a = ap.parse_args()
    w, map_changes, phases, beliefs, poses = read(a.bag)
    t0 = w[0, 0]
    if a.trace:
        trace(beliefs, poses, t0, *a.trace)
        return
    if a.poses:
        print_poses(poses, phases, t0, a.poses)
        return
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
