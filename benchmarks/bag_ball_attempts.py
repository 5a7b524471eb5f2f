#!/usr/bin/env python3
"""Where the balls are relative to the hand, over one recorded ball episode (no ROS; rosbags).

  benchmarks/bag_ball_attempts.py EPISODE.bag [--step 0.5] [--from T0] [--to T1]

Prints every STEP s of simulated time: the true phase (/sim/ground_truth/phase), the MAP state
(/supervisor/belief), the hand inflation command (/hand/inflation), the processed force
(/supervisor/wrench, tool frame), the tool position (/wam/pose, base frame), the number of balls
detected in the last image (/ball_detector/balls), and each ball's centre in the tool frame
(/sim/ground_truth/ball_poses; x toward the drawer's front plate when pointing down, z down;
a ball the experimenter has put aside shows as metres away; with --base, in the base frame).
Ground truth is read for analysis only. Bags from
`python -m online_behavior_selection.evaluation.episode --task ball_grasping ... --bag` have all
these topics. Run with the package's interpreter (`source tools/env.sh`).
"""

import argparse
import bisect
import pathlib
import sys

import numpy as np
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from scipy.spatial.transform import Rotation

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from bag_wrench_map import MSG_DIR, _stamp  # noqa: E402

from online_behavior_selection.common.world_description import load_world_params  # noqa: E402


def _register(store):
    for name in ("Belief", "BallDetection", "BallDetections"):
        store.register(
            get_types_from_msg(
                (MSG_DIR / f"{name}.msg").read_text(), f"online_behavior_selection/msg/{name}"
            )
        )


def read(bag):
    store = get_typestore(Stores.ROS1_NOETIC)
    _register(store)
    series = {k: [] for k in ("phase", "map", "inflation", "wrench", "pose", "balls", "seen")}
    with AnyReader([pathlib.Path(bag)], default_typestore=store) as reader:
        for conn, t, raw in reader.messages():
            topic, t = conn.topic, t * 1e-9
            if topic not in (
                "/sim/ground_truth/phase",
                "/supervisor/belief",
                "/hand/inflation",
                "/supervisor/wrench",
                "/wam/pose",
                "/sim/ground_truth/ball_poses",
                "/ball_detector/balls",
            ):
                continue
            m = reader.deserialize(raw, conn.msgtype)
            if topic == "/sim/ground_truth/phase":
                series["phase"].append((t, m.data))
            elif topic == "/supervisor/belief":
                series["map"].append((_stamp(m), m.map_state))
            elif topic == "/hand/inflation":
                series["inflation"].append((t, m.data))
            elif topic == "/supervisor/wrench":
                f = m.wrench.force
                series["wrench"].append((_stamp(m), np.array([f.x, f.y, f.z])))
            elif topic == "/wam/pose":
                p, q = m.pose.position, m.pose.orientation
                R = Rotation.from_quat([q.x, q.y, q.z, q.w]).as_matrix()
                series["pose"].append((_stamp(m), (np.array([p.x, p.y, p.z]), R)))
            elif topic == "/sim/ground_truth/ball_poses":
                xyz = np.array([[p.position.x, p.position.y, p.position.z] for p in m.poses])
                series["balls"].append((_stamp(m), xyz))
            else:
                series["seen"].append((_stamp(m), len(m.balls)))
    for key, rows in series.items():
        if not rows:
            raise SystemExit(f"{bag}: no messages for {key}")
    return series


def at(rows, t):
    i = bisect.bisect_right([r[0] for r in rows], t) - 1
    return rows[max(i, 0)][1]


def add_time_window(ap):
    """--from / --to: the stretch of the bag to print, s of simulated time from its start."""
    ap.add_argument("--from", dest="start", type=float, default=0.0, help="s from the start")
    ap.add_argument("--to", dest="stop", type=float, default=None, help="s from the start")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("bag")
    ap.add_argument("--step", type=float, default=0.5, help="s of simulated time")
    add_time_window(ap)
    ap.add_argument(
        "--base", action="store_true", help="ball centres in the base frame, not the tool frame"
    )
    a = ap.parse_args()
    s = read(a.bag)
    base_in_world = np.array(load_world_params().robot.base_xyz)  # base_yaw 0 as shipped
    t0 = s["wrench"][0][0]
    stop = a.stop if a.stop is not None else s["wrench"][-1][0] - t0
    np.set_printoptions(precision=3, suppress=True)
    frame = "base" if a.base else "tool"
    print(
        f"t_s  true_phase  MAP  inflation  F_tool(x y z)  tool_base(x y z)  seen  balls_in_{frame}"
    )
    for rel in np.arange(a.start, stop, a.step):
        t = t0 + rel
        p, R = at(s["pose"], t)
        tool_world = p + base_in_world
        balls = [b - base_in_world if a.base else R.T @ (b - tool_world) for b in at(s["balls"], t)]
        text = " ".join(f"[{b[0]:+.2f} {b[1]:+.2f} {b[2]:+.2f}]" for b in balls)
        print(
            f"{rel:6.1f} {at(s['phase'], t):20s} {at(s['map'], t):20s} "
            f"{at(s['inflation'], t):4.2f} {at(s['wrench'], t)} {p} {at(s['seen'], t)}  {text}"
        )


if __name__ == "__main__":
    main()
