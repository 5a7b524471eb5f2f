"""The one view-set format (vision/view_sets.py): each kind's geometry, the extensions for
other frames (azimuth axis, [lo, hi] angles, disk axes), the shipped simulator sets' poses kept
as recorded, and one-line errors naming file, key and value for bad sets."""

import copy
import pathlib

import numpy as np
import pytest
import yaml

from online_behavior_selection.common.config_check import ConfigError
from online_behavior_selection.vision.errors import VisionParamError
from online_behavior_selection.vision.view_sets import (
    load_task_views,
    load_view_sets,
    parse_view_sets,
    sample_inflations,
    sample_poses,
    world_seed,
)

REPO = pathlib.Path(__file__).resolve().parents[3]
SIM_VIEW_SETS = REPO / "config" / "views" / "view_sets.yaml"
SEEDS = {"count": 50, "seed": 1, "held_out_count": 5, "held_out_seed": 2}

# sum, sum of |.| of the `count` training poses, sum of their inflations: the poses the shipped
# training views were recorded from (before the formats were merged), kept bit for bit
RECORDED = {
    ("drawer_opening", "drawer_far"): (180.07233785163376, 891.74735897519, 27.968299103462545),
    ("drawer_opening", "pregrasp_view"): (89.54743609196011, 609.4067634155431, 42.0),
    ("drawer_opening", "drawer_near_off_axis"): (85.27004113797227, 588.5034923904967, 35.0),
    ("drawer_opening", "front_plate_view"): (84.74349464886228, 570.4298448736774, 79.465580077708),
    ("ball_grasping", "view_front"): (122.76371202679535, 569.8143362321139, 0.0),
    ("ball_grasping", "view_high"): (194.668737998762, 625.8799099360178, 0.0),
    ("ball_grasping", "view_steep"): (185.45545386255247, 566.5448836138204, 0.0),
    ("ball_grasping", "top_down"): (211.06115798847486, 524.946766279065, 0.0),
}


def one_task(sets, views_per_world=1):
    data = {"views_per_world": views_per_world, "goal_views": {}, "classes": sets}
    return parse_view_sets({"tasks": {"drawer_opening": data}}, "v.yaml")["drawer_opening"]


def one_set(**spec):
    return one_task({"a": spec | SEEDS}).view_sets["a"]


def test_the_simulators_sets_give_the_poses_its_views_were_recorded_from():
    tasks = load_view_sets(SIM_VIEW_SETS)
    assert {(t, n) for t, task in tasks.items() for n in task.view_sets} == set(RECORDED)
    for (task, name), (total, absolute, inflation) in RECORDED.items():
        s = tasks[task].view_sets[name]
        poses = np.array(sample_poses(s, s.count, s.seed))
        assert poses.sum() == pytest.approx(total, abs=1e-9)
        assert np.abs(poses).sum() == pytest.approx(absolute, abs=1e-9)
        assert sample_inflations(s, s.count, s.seed).sum() == pytest.approx(inflation, abs=1e-9)


def test_range_views_turn_about_the_given_axis_within_distance_and_angles():
    # the synthetic scene's frame: wall z = 0, image up +y, azimuth about y
    spec = {"kind": "range", "eye": [0.0, 0.1, 1.0], "target": [0.0, 0.1, 0.0]}
    spec |= {"up": [0, 1, 0], "axis": [0, 1, 0], "distance": [0.9, 1.1]}
    spec |= {"azimuth_deg": 20, "elevation_deg": [5, 15]}
    for T in sample_poses(one_set(**spec), 50, seed=3):
        to_target = np.array([0.0, 0.1, 0.0]) - T[:3, 3]
        distance = np.linalg.norm(to_target)
        assert 0.9 - 1e-9 <= distance <= 1.1 + 1e-9
        assert T[:3, 2] @ to_target / distance > 0.9999  # optical z at the target
        elevation = np.degrees(np.arcsin(-to_target[1] / distance))  # toward +y: above it
        assert 5 - 1e-6 <= elevation <= 15 + 1e-6
        azimuth = np.degrees(np.arctan2(-to_target[0], -to_target[2]))
        assert abs(azimuth) <= 20 + 1e-6
        np.testing.assert_allclose(T[:3, :3] @ T[:3, :3].T, np.eye(3), atol=1e-9)


def test_the_default_axis_is_z_and_a_number_is_a_symmetric_interval():
    spec = {"kind": "range", "eye": [0.7, 0.0, 0.5], "target": [0.0, 0.0, 0.4]}
    spec |= {"distance": [0.3, 0.9], "target_jitter": 0.05, "angle_deg": 3}
    implicit = one_set(**spec, azimuth_deg=25, elevation_deg=12)
    explicit = one_set(**spec, azimuth_deg=[-25, 25], elevation_deg=[-12, 12], axis=[0, 0, 2])
    for a, b in zip(sample_poses(implicit, 20, 4), sample_poses(explicit, 20, 4), strict=True):
        assert np.array_equal(a, b)


def test_sphere_and_disk_views_stay_near_the_centre_view():
    base = {"eye": [0.0, 0.2, 0.3], "target": [0.0, 0.2, 0.0], "up": [0, 1, 0], "radius": 0.03}
    for T in sample_poses(one_set(kind="sphere", **base), 50, 5):
        assert np.linalg.norm(T[:3, 3] - [0.0, 0.2, 0.3]) <= 0.03 + 1e-9
    disk = one_set(kind="disk", disk_axes=["x", "y"], **base)
    for T in sample_poses(disk, 50, 5):
        assert abs(T[2, 3] - 0.3) < 1e-12  # in the plane parallel to the wall
        assert np.linalg.norm(T[:2, 3] - [0.0, 0.2]) <= 0.03 + 1e-9
        np.testing.assert_allclose(T[:3, 2], [0.0, 0.0, -1.0], atol=1e-9)


def test_top_down_views_are_range_views_moved_by_translate():
    spec = {"kind": "range", "eye": [0.8, 0.0, 0.6], "target": [0.8, 0.0, 0.2], "up": [-1, 0, 0]}
    spec |= {"distance": [0.25, 0.45], "azimuth_deg": 0, "elevation_deg": 0}
    spec |= {"translate": [0.05, 0.08, 0.0]}
    for T in sample_poses(one_set(**spec), 40, 6):
        np.testing.assert_allclose(T[:3, 2], [0, 0, -1], atol=1e-9)
        assert 0.45 - 1e-9 <= T[2, 3] <= 0.65 + 1e-9
        assert abs(T[0, 3] - 0.8) <= 0.05 + 1e-9 and abs(T[1, 3]) <= 0.08 + 1e-9


def test_splits_labels_and_world_seeds():
    task = one_task(
        {
            "a": {"kind": "sphere", "eye": [1, 0, 0], "target": [0, 0, 0], "radius": 0} | SEEDS,
            "b": {"kind": "sphere", "eye": [1, 0, 0], "target": [0, 0, 0], "radius": 0}
            | SEEDS
            | {"class": "a", "hand_inflation": [0.2, 0.4]},
        },
        views_per_world=3,
    )
    assert task.classes == ["a"] and task.view_sets["b"].label == "a"
    assert task.view_sets["a"].split("train") == (50, 1)
    assert task.view_sets["a"].split("held_out") == (5, 2)
    assert task.view_sets["b"].hand_inflation == (0.2, 0.4)
    assert task.view_sets["a"].hand_inflation == (0.0, 0.0)  # optional: no hand to inflate
    assert [world_seed(7, i, 3) for i in range(7)] == [700000] * 3 + [700001] * 3 + [700002]
    with pytest.raises(ConfigError, match=r"views.yaml: key 'tasks.ball_grasping' is missing"):
        load_task_views(REPO / "config/vision/synthetic_drawer_views.yaml", "ball_grasping")


def _edit(path, value):
    def edit(sets):
        *keys, last = path.split(".")
        entry = sets
        for key in keys:
            entry = entry[key]
        if value is None:
            del entry[last]
        else:
            entry[last] = value

    return edit


@pytest.mark.parametrize(
    "key, value, message",
    [
        ("drawer_far.kind", "orbit", r"drawer_far.kind' = 'orbit': must be one of"),
        ("front_plate_view.radius", None, r"front_plate_view.radius' is missing"),
        ("pregrasp_view.count", 0, r"pregrasp_view.count' = 0: must be in"),
        ("pregrasp_view.eye", [0, 0], r"pregrasp_view.eye' = \[0, 0\]: must be a list of 3"),
        ("pregrasp_view.colour", 3, r"pregrasp_view.colour' = 3: unknown key"),
        ("drawer_far.azimuth_deg", [20, -20], r"azimuth_deg' = \[20, -20\]: must be \[low, high\]"),
        ("drawer_far.elevation_deg", -5, r"drawer_far.elevation_deg' = -5: must be in"),
        ("drawer_far.axis", [0, 0, 0], r"drawer_far.axis' = \[0.0, 0.0, 0.0\]: must not be zero"),
        ("front_plate_view.disk_axes", ["y", "x"], r"disk_axes' = \['y', 'x'\]: must be two"),
        ("pregrasp_view.up", [0, 0, 1], r"pregrasp_view.up' = \[0.0, 0.0, 1.0\]: is parallel"),
        ("drawer_far.held_out_seed", 1, r"drawer_far.held_out_seed' = 1: must differ"),
    ],
)
def test_bad_view_sets_stop_with_one_line_naming_file_key_and_value(tmp_path, key, value, message):
    data = yaml.safe_load((REPO / "config/vision/synthetic_drawer_views.yaml").read_text())
    data = copy.deepcopy(data)
    _edit(key, value)(data["tasks"]["drawer_opening"]["classes"])
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError, match=r"bad.yaml: key 'tasks.drawer_opening.classes.") as e:
        load_view_sets(bad)
    assert len(str(e.value).splitlines()) == 1
    assert __import__("re").search(message, str(e.value)), str(e.value)


def test_vision_parameter_errors_are_config_errors():
    assert issubclass(VisionParamError, ConfigError)
