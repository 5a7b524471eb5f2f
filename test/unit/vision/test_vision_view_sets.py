"""Training-view poses: each view kind's geometry, and one-line errors for bad view sets."""

import numpy as np
import pytest

from online_behavior_selection.vision.errors import VisionParamError
from online_behavior_selection.vision.training_views import sample_view_poses, validate_view_set


def rng():
    return np.random.default_rng(3)


def test_distance_views_look_at_the_target_from_about_a_metre():
    spec = {"label": "free_space", "kind": "distance", "count": 50, "target": [1.0, 0.0, 0.4]}
    spec |= {"direction": [-1, 0, 0], "distance": [0.9, 1.1], "azimuth_deg": [-20, 20]}
    spec |= {"elevation_deg": [-10, 10]}
    validate_view_set(spec, "views.yaml")
    for T in sample_view_poses(spec, rng(), "views.yaml"):
        to_target = np.array([1.0, 0.0, 0.4]) - T[:3, 3]
        assert 0.9 - 1e-9 <= np.linalg.norm(to_target) <= 1.1 + 1e-9
        assert T[:3, 2] @ to_target / np.linalg.norm(to_target) > 0.9999  # optical z at target
        assert T[0, 3] < 1.0  # in front of the drawer (direction -x)
        np.testing.assert_allclose(T[:3, :3] @ T[:3, :3].T, np.eye(3), atol=1e-9)


def test_sphere_and_disk_views_stay_near_the_nominal_view():
    base = {"count": 50, "eye": [0.6, 0.0, 0.4], "target": [1.0, 0.0, 0.4], "radius_m": 0.03}
    for T in sample_view_poses({"label": "pg", "kind": "sphere", **base}, rng(), "v"):
        assert np.linalg.norm(T[:3, 3] - [0.6, 0.0, 0.4]) <= 0.03 + 1e-9
    for T in sample_view_poses({"label": "fp", "kind": "disk", **base}, rng(), "v"):
        assert abs(T[0, 3] - 0.6) < 1e-9  # in the plane normal to the viewing direction
        assert np.linalg.norm(T[1:3, 3] - [0.0, 0.4]) <= 0.03 + 1e-9
        np.testing.assert_allclose(T[:3, 2], [1.0, 0.0, 0.0], atol=1e-9)


def test_top_down_views_point_down_within_the_extent():
    spec = {"label": "top_down", "kind": "top_down", "count": 40, "centre": [0.8, 0.0, 0.2]}
    spec |= {"height_m": [0.25, 0.45], "half_extent_m": [0.05, 0.08], "yaw_deg": [-30, 30]}
    for T in sample_view_poses(spec, rng(), "v"):
        np.testing.assert_allclose(T[:3, 2], [0, 0, -1], atol=1e-9)
        assert 0.45 <= T[2, 3] <= 0.65 + 1e-9
        assert abs(T[0, 3] - 0.8) <= 0.05 and abs(T[1, 3]) <= 0.08


@pytest.mark.parametrize(
    "spec, message",
    [
        ({"label": "a", "kind": "orbit", "count": 3}, r"v\.yaml: a\.kind='orbit'"),
        (
            {"label": "a", "kind": "disk", "eye": [0, 0, 0], "target": [1, 0, 0]},
            r"a\.radius_m=None",
        ),
        ({"label": "", "kind": "sphere"}, r"label=''"),
        (
            {"label": "a", "kind": "disk", "count": 0, "eye": [0, 0, 0], "target": [1, 0, 0]}
            | {"radius_m": 0.1},
            r"a\.count=0",
        ),
        (
            {"label": "a", "kind": "sphere", "count": 2, "eye": [0, 0], "target": [1, 0, 0]}
            | {"radius_m": 0.1},
            r"eye=\[0, 0\]: need a list of 3",
        ),
        (
            {"label": "a", "kind": "sphere", "count": 2, "eye": [0, 0, 0], "target": [1, 0, 0]}
            | {"radius_m": 0.1, "colour": 3},
            r"a\.colour=3: unknown key",
        ),
    ],
)
def test_bad_view_sets_stop_with_one_line_naming_the_key(spec, message):
    with pytest.raises(VisionParamError, match=message):
        validate_view_set(spec, "v.yaml")
