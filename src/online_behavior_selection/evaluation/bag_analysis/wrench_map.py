"""The processed wrench and the MAP state of one episode bag.

Prints, per window of simulated time: the std and mean of the supervisor's processed force
(/supervisor/wrench, Fx Fy Fz), how many times the MAP state changed (/supervisor/belief), and the
true phase (/sim/ground_truth/phase) at the window's middle; then per true phase the mean and
std of the whole processed wrench. With --trace, instead, every Belief between T0 and T1 s (from
the first wrench): MAP, probabilities and FT log-likelihoods, and the tool-frame velocity from
/wam/pose over the preceding 50 ms. With --poses, instead, every STEP s: the tool position and
the tool z axis (base frame, /wam/pose) and the true phase.
"""

from __future__ import annotations

import bisect
import collections

import numpy as np

from ...common.bags import BagError, messages, open_bag, stamp_seconds
from ...common.geometry import quaternion_to_matrix
from .series import at

TOPICS = ("/supervisor/wrench", "/supervisor/belief", "/wam/pose", "/sim/ground_truth/phase")


def read(bag):
    """(wrench rows [t, Fx, Fy, Fz, Tx, Ty, Tz], MAP changes [(t, state)], phases [(t, phase)],
    beliefs [(t, map_state, probabilities, ft_log_likelihood)], poses [(t, p, R)])."""
    wrench, map_changes, phases, beliefs, poses = [], [], [], [], []
    with open_bag(bag) as reader:
        for topic, t, m in messages(reader, TOPICS):
            if topic == "/supervisor/wrench":
                f, tq = m.wrench.force, m.wrench.torque
                wrench.append([stamp_seconds(m), f.x, f.y, f.z, tq.x, tq.y, tq.z])
            elif topic == "/supervisor/belief":
                stamp = stamp_seconds(m)
                beliefs.append((stamp, m.map_state, m.probabilities, m.ft_log_likelihood))
                if not map_changes or map_changes[-1][1] != m.map_state:
                    map_changes.append((stamp, m.map_state))
            elif topic == "/wam/pose":
                p, q = m.pose.position, m.pose.orientation
                R = quaternion_to_matrix(q.x, q.y, q.z, q.w)
                poses.append((stamp_seconds(m), np.array([p.x, p.y, p.z]), R))
            elif not phases or phases[-1][1] != m.data:
                phases.append((t * 1e-9, m.data))
    if not wrench or not phases:
        raise BagError(f"{bag}: needs /supervisor/wrench and /sim/ground_truth/phase")
    return np.array(wrench), map_changes, phases, beliefs, poses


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
            f"{s:7.1f} p {np.round(p, 3)} z_tool {np.round(R[:, 2], 2)} phase {at(phases, t0 + s)}"
        )


def add_arguments(parser):
    parser.add_argument("--window", type=float, default=2.0, help="s of simulated time")
    parser.add_argument(
        "--trace", type=float, nargs=2, metavar=("T0", "T1"), help="s from the start"
    )
    parser.add_argument("--poses", type=float, metavar="STEP", help="s between printed poses")


def run(a):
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
        phase = at(phases, t0 + start + a.window / 2)
        print(f"{start:8.0f}  {w[sel, 1:4].std(0)}  {w[sel, 1:4].mean(0)}  {changes:11d}  {phase}")
    labels = [at(phases, t) for t in w[:, 0]]
    print("\ntrue phase: samples, wrench mean / std (Fx Fy Fz Tx Ty Tz)")
    for phase, n in collections.Counter(labels).items():
        sel = np.array([lab == phase for lab in labels])
        print(f"{phase:20s} {n:6d}  {w[sel, 1:].mean(0)} / {w[sel, 1:].std(0)}")
