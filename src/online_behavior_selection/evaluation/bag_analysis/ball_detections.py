"""What the ball detector reported against where the balls were, over one recorded ball episode.

For a detection set every EVERY s of simulated time (by image stamp): each detected centre
(/ball_detector/balls, camera optical frame) and each true ball centre within 0.5 m of the tool
(/sim/ground_truth/ball_poses), both in the tool frame at the image's time (/wam/pose; x toward
the drawer's front plate when pointing down, z down). The camera mount is read from the bag's
/tf_static (robot_state_publisher: the URDF), not assumed. "nan" is a detection without depth.
"""

from __future__ import annotations

import numpy as np

from ...common.bags import BagError, messages, open_bag, stamp_seconds
from ...common.geometry import pose_matrix
from ...common.world_description import load_world_params
from .series import add_time_window, at

TOOL, CAMERA = "wam/tool", "camera_color_optical_frame"
TOPICS = ("/tf_static", "/wam/pose", "/ball_detector/balls", "/sim/ground_truth/ball_poses")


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
        raise BagError(f"/tf_static: no chain between {target} and {source}")
    return np.linalg.inv(T_root_target) @ T_root_source


def read(bag):
    """(static tf edges, tool poses [(t, T_base_tool)], true balls [(t, xyz)], detections)."""
    edges, poses, truth, detections = {}, [], [], []
    with open_bag(bag) as reader:
        for topic, _t, m in messages(reader, TOPICS):
            if topic == "/tf_static":
                for tf in m.transforms:
                    edges[tf.child_frame_id] = (tf.header.frame_id, pose_matrix(tf.transform))
            elif topic == "/wam/pose":
                poses.append((stamp_seconds(m), pose_matrix(m.pose)))
            elif topic == "/sim/ground_truth/ball_poses":
                xyz = np.array([[b.position.x, b.position.y, b.position.z] for b in m.poses])
                truth.append((stamp_seconds(m), xyz))
            else:
                xyz = np.array([[b.position.x, b.position.y, b.position.z] for b in m.balls])
                detections.append((stamp_seconds(m), xyz.reshape(-1, 3)))
    for name, rows in (("/wam/pose", poses), ("ground truth", truth), ("detections", detections)):
        if not rows:
            raise BagError(f"{bag}: no messages on {name}")
    return edges, poses, truth, detections


def _text(points):
    return " ".join(f"[{p[0]:+.3f} {p[1]:+.3f} {p[2]:+.3f}]" for p in points) or "-"


def add_arguments(parser):
    parser.add_argument("--every", type=float, default=0.25, help="s between rows")
    add_time_window(parser)


def run(a):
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
        T_tool_base = np.linalg.inv(at(poses, stamp))
        seen = [(T_tool_camera @ np.append(p, 1.0))[:3] for p in xyz]
        true = [(T_tool_base @ np.append(b - base_in_world, 1.0))[:3] for b in at(truth, stamp)]
        true = [b for b in true if np.linalg.norm(b) < 0.5]
        print(f"{rel:6.2f} {_text(seen)}  |  {_text(true)}")
