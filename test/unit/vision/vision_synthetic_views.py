"""Shared synthetic data for the vision tests: the drawer task's three view classes rendered
from a textured drawer front (paper Sec. IV-A: ~1 m views, a sphere around pre-grasp, a disk on
the front plate). World: the wall is the plane z = 0, cameras in front of it at z > 0."""

import functools

import numpy as np

from online_behavior_selection.vision.synthetic import PlaneSceneRenderer, drawer_scene_texture
from online_behavior_selection.vision.training_views import sample_view_poses

UP = [0.0, 1.0, 0.0]
HANDLE = [0.0, 0.165, 0.0]
VIEW_SETS = [
    {
        "label": "drawer_far",
        "kind": "distance",
        "count": 40,
        "target": [0.0, 0.1, 0.0],
        "direction": [0.0, 0.0, 1.0],
        "distance": [0.85, 1.1],
        "azimuth_deg": [-25, 25],
        "elevation_deg": [-15, 20],
        "target_jitter_m": 0.1,
        "angle_deg": 4,
        "up": UP,
    },
    {
        "label": "pregrasp_view",
        "kind": "sphere",
        "count": 40,
        "eye": [0.0, 0.165, 0.25],
        "target": HANDLE,
        "radius_m": 0.03,
        "angle_deg": 4,
        "up": UP,
    },
    {
        "label": "front_plate_view",
        "kind": "disk",
        "count": 40,
        "eye": [0.0, 0.23, 0.09],
        "target": [0.0, 0.23, 0.0],
        "radius_m": 0.04,
        "angle_deg": 3,
        "up": UP,
    },
]
CLASSES = sorted(v["label"] for v in VIEW_SETS)


@functools.lru_cache(maxsize=1)
def renderer() -> PlaneSceneRenderer:
    texture, metres_per_px = drawer_scene_texture()
    return PlaneSceneRenderer(texture, metres_per_px)


def labelled_views(seed: int, per_class: int):
    """[(image, label)] with poses and noise drawn from `seed` (training and test differ)."""
    rng = np.random.default_rng(seed)
    render = renderer()
    samples = []
    for spec in VIEW_SETS:
        for T in sample_view_poses(spec, rng, "synthetic", count=per_class):
            samples.append((render(T, rng), spec["label"]))
    return samples
