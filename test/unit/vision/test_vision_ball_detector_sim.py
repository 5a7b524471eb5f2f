"""Ball detector against the simulator's ground truth on its own renders: top-down views of the
ball task (config/views/view_sets.yaml, camera placed by IK, MuJoCo colour + aligned depth),
balls from the model's ball bodies, with the shipped histogram and parameters."""

import pathlib

import numpy as np
import pytest
import yaml

from online_behavior_selection.common.world_description import load_world_params
from online_behavior_selection.simulation.view_capture import (
    UnreachableError,
    ViewCapture,
    load_view_sets,
    sample_poses,
)
from online_behavior_selection.simulation.world import World
from online_behavior_selection.vision.ball_detector import (
    BallDetector,
    BallDetectorParams,
    load_histogram,
)

REPO = pathlib.Path(__file__).resolve().parents[3]
WORLDS, VIEWS_PER_WORLD = 30, 2
MIN_VISIBLE = 0.5


def true_balls(world, capture, view, ball_radius):
    """(u, v, radius_px, centre in the camera frame, visible fraction) of every ball in front
    of the camera; visible = disc pixels inside the image whose depth is the ball's."""
    T_camera_world = np.linalg.inv(capture.world_from_base() @ view.T_base_camera)
    K, depth = view.K, view.depth_mm.astype(float) / 1000.0
    h, w = depth.shape
    balls = []
    for body in world.ball_bodies:
        p = T_camera_world[:3, :3] @ world.data.xpos[body] + T_camera_world[:3, 3]
        if p[2] <= 0.05:
            continue
        u, v = K[0, 0] * p[0] / p[2] + K[0, 2], K[1, 1] * p[1] / p[2] + K[1, 2]
        r = K[0, 0] * ball_radius / p[2]
        n = int(r) + 1
        dy, dx = np.mgrid[-n : n + 1, -n : n + 1]
        disc = dx**2 + dy**2 <= r * r
        xs, ys = (dx + int(round(u)))[disc], (dy + int(round(v)))[disc]
        inside = (xs >= 0) & (xs < w) & (ys >= 0) & (ys < h)
        seen = np.zeros(len(xs), bool)
        seen[inside] = np.abs(depth[ys[inside], xs[inside]] - p[2]) < ball_radius + 0.01
        balls.append((u, v, r, p, float(seen.mean())))
    return balls


@pytest.fixture(scope="module")
def detector():
    with open(REPO / "config/vision/ball_detector.yaml") as f:
        params = BallDetectorParams.from_dict(yaml.safe_load(f), "ball_detector.yaml")
    return BallDetector(load_histogram(str(REPO / "config/vision/ball_histogram.npz")), params)


def test_precision_and_recall_at_least_95_percent_on_simulator_top_down_views(detector):
    world_params = load_world_params()
    top_down = load_view_sets(REPO / "config/views/view_sets.yaml")["ball_grasping"]
    view_set = top_down.view_sets["top_down"]
    tp = fp = fn = 0
    errors = []
    for seed in range(WORLDS):
        world = World(world_params, top_down.world_task, seed=seed)
        with ViewCapture(world) as capture:
            for T_front_camera in sample_poses(view_set, VIEWS_PER_WORLD, 500 + seed):
                try:
                    view = capture.capture(capture.front_frame_in_base() @ T_front_camera)
                except UnreachableError:
                    continue
                truths = true_balls(world, capture, view, world_params.balls.radius)
                used = set()
                for d in detector.detect(view.image, view.depth_mm, view.K):
                    near = [
                        i
                        for i, t in enumerate(truths)
                        if i not in used
                        and np.hypot(t[0] - d.u, t[1] - d.v) < max(0.5 * t[2], d.radius_px)
                    ]
                    if near:
                        used.add(near[0])
                        if truths[near[0]][4] >= MIN_VISIBLE:
                            tp += 1
                            errors.append(np.linalg.norm(np.array(d.position) - truths[near[0]][3]))
                        continue
                    # a sliver of a ball mostly hidden or outside the image: neither right nor wrong
                    if not any(
                        np.hypot(t[0] - d.u, t[1] - d.v) < t[2] + d.radius_px
                        for t in truths
                        if t[4] < MIN_VISIBLE
                    ):
                        fp += 1
                fn += sum(1 for i, t in enumerate(truths) if i not in used and t[4] >= MIN_VISIBLE)
    assert tp >= 80, tp  # the views really show balls
    assert tp / (tp + fp) >= 0.95 and tp / (tp + fn) >= 0.95, (tp, fp, fn)
    assert np.median(errors) < 0.005
