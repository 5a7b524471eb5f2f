#!/usr/bin/env python3
"""What the ball detector reported against where the balls were, over one recorded ball episode
(no ROS; rosbags).

  benchmarks/bag_ball_detections.py EPISODE.bag [--every 0.25] [--from T0] [--to T1]

For a detection set every EVERY s of simulated time (by image stamp): each detected centre
(/ball_detector/balls, camera optical frame) and each true ball centre within 0.5 m of the tool
(/sim/ground_truth/ball_poses), both in the tool frame at the image's time (/wam/pose; x toward
the drawer's front plate when pointing down, z down). The camera mount is read from the bag's
/tf_static (robot_state_publisher: the URDF), not assumed. "nan" is a detection without depth.
Ground truth is read for analysis only. Bags from
`python -m online_behavior_selection.evaluation.episode --task ball_grasping ... --bag` have all
these topics. Run with the package's interpreter (`source tools/env.sh`).
"""

import argparse
import pathlib
import sys

import numpy as np
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore
from scipy.spatial.transform import Rotation

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from bag_ball_attempts import _register, add_time_window, at  # noqa: E402
from bag_wrench_map import _stamp  # noqa: E402

from online_behavior_selection.common.world_description import load_world_params  # noqa: E402

TOOL, CAMERA = "wam/tool", "camera_color_optical_frame"
TOPICS = ("/tf_static", "/wam/pose", "/ball_detector/balls", "/sim/ground_truth/ball_poses")


def _matrix(translation, quaternion):
    T = np.eye(4)
    T[:3, :3] = Rotation.from_quat(quaternion).as_matrix()
    T[:3, 3] = translation
    return T


def static_transform(edges, target, source):
    """T (4x4) taking points in `source` to `target`, through the static tree {child: (parent,
    T_parent_child)}."""

    def to_root(frame):
        chain, T = [frame], np.eye(4)
        while frame in edges:
            parent, T_pc = edges[frame]
            T = T_pc @ T
            frame = parent
            chain.append(frame)
        return chain, T

    chain_t, T_root_target = to_root(target)
    chain_s, T_root_source = to_root(source)
    if chain_t[-1] != chain_s[-1]:
        raise SystemExit(f"/tf_static: no chain between {target} and {source}")
    return np.linalg.inv(T_root_target) @ T_root_source


def read(bag):
    store = get_typestore(Stores.ROS1_NOETIC)
    _register(store)
    edges, poses, truth, detections = {}, [], [], []
    with AnyReader([pathlib.Path(bag)], default_typestore=store) as reader:
        conns = [c for c in reader.connections if c.topic in TOPICS]
        for conn, _t, raw in reader.messages(connections=conns):
            m = reader.deserialize(raw, conn.msgtype)
            if conn.topic == "/tf_static":
                for tf in m.transforms:
                    tr, q = tf.transform.translation, tf.transform.rotation
                    T = _matrix([tr.x, tr.y, tr.z], [q.x, q.y, q.z, q.w])
                    edges[tf.child_frame_id] = (tf.header.frame_id, T)
            elif conn.topic == "/wam/pose":
                p, q = m.pose.position, m.pose.orientation
                poses.append((_stamp(m), _matrix([p.x, p.y, p.z], [q.x, q.y, q.z, q.w])))
            elif conn.topic == "/sim/ground_truth/ball_poses":
                xyz = np.array([[b.position.x, b.position.y, b.position.z] for b in m.poses])
                truth.append((_stamp(m), xyz))
            else:
                xyz = np.array([[b.position.x, b.position.y, b.position.z] for b in m.balls])
                detections.append((_stamp(m), xyz.reshape(-1, 3)))
    for name, rows in (("/wam/pose", poses), ("ground truth", truth), ("detections", detections)):
        if not rows:
            raise SystemExit(f"{bag}: no messages on {name}")
    return edges, poses, truth, detections


def _text(points):
    return " ".join(f"[{p[0]:+.3f} {p[1]:+.3f} {p[2]:+.3f}]" for p in points) or "-"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("bag")
    ap.add_argument("--every", type=float, default=0.25, help="s of simulated time between rows")
    add_time_window(ap)
    a = ap.parse_args()
    edges, poses, truth, detections = read(a.bag)
    T_tool_camera = static_transform(edges, TOOL, CAMERA)
    base_in_world = np.array(load_world_params().robot.base_xyz)  # base_yaw 0 as shipped
    t0 = poses[0][0]
    print("t_s  detected_in_tool  |  true_in_tool (within 0.5 m)")
    last = -np.inf
    for stamp, xyz in detections:
        rel = stamp - t0
        if rel < a.start or (a.stop is not None and rel > a.stop) or rel - last < a.every:
            continue
        last = rel
        T_base_tool = at(poses, stamp)
        T_tool_base = np.linalg.inv(T_base_tool)
        seen = [(T_tool_camera @ np.append(p, 1.0))[:3] for p in xyz]
        true = [(T_tool_base @ np.append(b - base_in_world, 1.0))[:3] for b in at(truth, stamp)]
        true = [b for b in true if np.linalg.norm(b) < 0.5]
        print(f"{rel:6.2f} {_text(seen)}  |  {_text(true)}")


if __name__ == "__main__":
    main()
