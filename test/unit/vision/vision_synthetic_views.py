"""Shared synthetic data for the vision tests: the drawer task's three view classes rendered
from a textured drawer front (paper Sec. IV-A: ~1 m views, a sphere around pre-grasp, a disk on
the front plate), with the shipped view sets config/vision/synthetic_drawer_views.yaml. World:
the wall is the plane z = 0, cameras in front of it at z > 0."""

import functools
import pathlib

import numpy as np

from online_behavior_selection.vision.synthetic import PlaneSceneRenderer, drawer_scene_texture
from online_behavior_selection.vision.view_sets import load_task_views, sample_poses

REPO = pathlib.Path(__file__).resolve().parents[3]
VIEW_SETS_FILE = REPO / "config" / "vision" / "synthetic_drawer_views.yaml"
TASK_VIEWS = load_task_views(VIEW_SETS_FILE, "drawer_opening")
CLASSES = sorted(TASK_VIEWS.classes)


@functools.lru_cache(maxsize=1)
def renderer() -> PlaneSceneRenderer:
    texture, metres_per_px = drawer_scene_texture()
    return PlaneSceneRenderer(texture, metres_per_px)


def labelled_views(seed: int, per_class: int):
    """[(image, label)] with poses and noise drawn from `seed` (training and test differ): each
    set's poses from its own seed and `seed`, the image noise from `seed`."""
    rng = np.random.default_rng(seed)
    render = renderer()
    samples = []
    for s in TASK_VIEWS.view_sets.values():
        for T in sample_poses(s, per_class, s.seed * 1000 + seed):
            samples.append((render(T, rng), s.label))
    return samples
