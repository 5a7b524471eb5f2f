"""Where the balls are relative to the hand, over one recorded ball episode.

Prints every STEP s of simulated time: the true phase (/sim/ground_truth/phase), the MAP state
(/supervisor/belief), the hand inflation command (/hand/inflation), the processed force
(/supervisor/wrench, tool frame), the tool position (/wam/pose, base frame), the number of balls
detected in the last image (/ball_detector/balls), and each ball's centre in the tool frame
(/sim/ground_truth/ball_poses; x toward the drawer's front plate when pointing down, z down;
a ball the experimenter has put aside shows as metres away; with --base, in the base frame).
"""

from __future__ import annotations

import numpy as np

from ...common.bags import BagError, messages, open_bag, stamp_seconds
from ...common.geometry import quaternion_to_matrix
from ...common.world_description import load_world_params
from .series import add_time_window, at

TOPICS = {
    "/sim/ground_truth/phase": "phase",
    "/supervisor/belief": "map",
    "/hand/inflation": "inflation",
    "/supervisor/wrench": "wrench",
    "/wam/pose": "pose",
    "/sim/ground_truth/ball_poses": "balls",
    "/ball_detector/balls": "seen",
}


def read(bag):
    """{series name: [(t, value)]} of the topics above; BagError if one has no messages."""
    series = {k: [] for k in TOPICS.values()}
    with open_bag(bag) as reader:
        for topic, t, m in messages(reader, TOPICS):
            key, t = TOPICS[topic], t * 1e-9
            if key in ("phase", "inflation"):
                series[key].append((t, m.data))
            elif key == "map":
                series[key].append((stamp_seconds(m), m.map_state))
            elif key == "wrench":
                f = m.wrench.force
                series[key].append((stamp_seconds(m), np.array([f.x, f.y, f.z])))
            elif key == "pose":
                p, q = m.pose.position, m.pose.orientation
                R = quaternion_to_matrix(q.x, q.y, q.z, q.w)
                series[key].append((stamp_seconds(m), (np.array([p.x, p.y, p.z]), R)))
            elif key == "balls":
                xyz = np.array([[p.position.x, p.position.y, p.position.z] for p in m.poses])
                series[key].append((stamp_seconds(m), xyz))
            else:
                series[key].append((stamp_seconds(m), len(m.balls)))
    for key, rows in series.items():
        if not rows:
            raise BagError(f"{bag}: no messages for {key}")
    return series


def add_arguments(parser):
    parser.add_argument("--step", type=float, default=0.5, help="s of simulated time")
    add_time_window(parser)
    parser.add_argument(
        "--base", action="store_true", help="ball centres in the base frame, not the tool frame"
    )


def run(a):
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
