"""The simulator's view recorder: IK camera placement, rendering, view-set sampling, goal-view
files (simulation/view_capture.py, tools/record_sim_views.py, config/views/view_sets.yaml)."""

import importlib.util
import math
import pathlib

import numpy as np
import pytest
import yaml

from online_behavior_selection.common.config_check import ConfigError
from online_behavior_selection.common.world_description import load_world_params
from online_behavior_selection.simulation.view_capture import (
    UnreachableError,
    ViewCapture,
    load_view_sets,
    look_at,
    pose_error,
    sample_inflations,
    sample_poses,
)
from online_behavior_selection.simulation.world import World
from online_behavior_selection.vision.views import read_goal_view

REPO = pathlib.Path(__file__).resolve().parents[3]
VIEW_SETS = REPO / "config" / "views" / "view_sets.yaml"


def _tool():
    spec = importlib.util.spec_from_file_location(
        "record_sim_views", REPO / "tools/record_sim_views.py"
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def params():
    return load_world_params()


@pytest.fixture(scope="module")
def view_sets():
    return load_view_sets(VIEW_SETS)


@pytest.fixture(scope="module")
def drawer_capture(params):
    capture = ViewCapture(World(params, "drawer", seed=3))
    yield capture
    capture.close()


@pytest.fixture(scope="module")
def balls_capture(params):
    capture = ViewCapture(World(params, "balls", seed=5))
    yield capture
    capture.close()


def test_ik_reaches_the_requested_camera_poses(drawer_capture, balls_capture, view_sets):
    cases = []
    for capture, task in ((drawer_capture, "drawer_opening"), (balls_capture, "ball_grasping")):
        for label, s in view_sets[task].view_sets.items():
            for T_front in sample_poses(s, 2, seed=99):
                cases.append((capture, label, capture.front_frame_in_base() @ T_front))
    reached = 0
    for capture, label, T_target in cases:
        try:
            view = capture.capture(T_target)
        except UnreachableError:
            continue
        reached += 1
        dp, da = pose_error(view.T_base_camera, T_target)
        assert dp < 0.005 and math.degrees(da) < 1.0, (label, dp, math.degrees(da))
        # the pose is measured on the model, not echoed: the camera body sits there
        world = capture.world
        assert np.allclose(world.arm_q(), view.q)
    assert reached >= len(cases) - 2, f"only {reached} of {len(cases)} view-set poses reachable"


def test_unreachable_poses_are_refused(drawer_capture):
    too_far = look_at([2.5, 0.0, 0.0], [3.5, 0.0, 0.0], [0, 0, 1])
    with pytest.raises(UnreachableError, match="not reachable"):
        drawer_capture.capture(too_far)
    # inside the cabinet's lower carcass, behind the drawer front: through the furniture
    inside = drawer_capture.front_frame_in_base() @ look_at(
        [-0.15, 0.1, 0.40], [-0.6, 0.1, 0.40], [0, 0, 1]
    )
    assert drawer_capture.solve(inside) is None


def test_rendered_image_fits_k_and_depth_measures_the_front(drawer_capture, params):
    # head-on, 0.50 m in front of the plate, beside the handle so the centre ray hits the plate
    T_front = look_at([0.50, 0.12, 0.44], [0.0, 0.12, 0.44], [0, 0, 1])
    view = drawer_capture.capture(drawer_capture.front_frame_in_base() @ T_front)
    h, w = view.image.shape[:2]
    assert view.image.dtype == np.uint8 and view.image.shape == (
        params.camera.height,
        params.camera.width,
        3,
    )
    assert view.depth_mm.dtype == np.uint16 and view.depth_mm.shape == (h, w)
    assert view.K[0, 0] == params.camera.focal_px and view.K[1, 1] == params.camera.focal_px
    assert (2 * view.K[0, 2] + 1, 2 * view.K[1, 2] + 1) == (w, h)
    centre_mm = float(np.median(view.depth_mm[h // 2 - 2 : h // 2 + 3, w // 2 - 2 : w // 2 + 3]))
    assert abs(centre_mm - 500.0) < 20.0, centre_mm
    # BGR: the fluorescent balls are absent here, the plate texture is warm (red > blue on avg)
    b, _, r = (
        view.image[h // 2 - 40 : h // 2 + 40, w // 2 - 40 : w // 2 + 40].reshape(-1, 3).mean(0)
    )
    assert r > b


def test_view_set_sampling_is_deterministic_by_seed(view_sets):
    for task in view_sets.values():
        for s in task.view_sets.values():
            a, b = sample_poses(s, 5, seed=17), sample_poses(s, 5, seed=17)
            c = sample_poses(s, 5, seed=18)
            assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
            assert not all(np.allclose(x, y) for x, y in zip(a, c, strict=True))
            assert np.array_equal(sample_inflations(s, 5, 17), sample_inflations(s, 5, 17))
            for T in a:
                assert np.allclose(T[:3, :3].T @ T[:3, :3], np.eye(3), atol=1e-9)
                if s.kind == "sphere":
                    assert np.linalg.norm(T[:3, 3] - s.eye) <= s.radius + 1e-12
                elif s.kind == "disk":
                    assert abs(T[0, 3] - s.eye[0]) < 1e-12  # the plane of the plate
                    assert np.linalg.norm(T[1:3, 3] - s.eye[1:3]) <= s.radius + 1e-12
                else:
                    shift = np.abs(T[:3, 3] - s.eye)  # never beyond the farthest distance
                    assert np.linalg.norm(shift) <= s.distance[1] + np.linalg.norm(s.translate)


def test_view_sets_match_the_task_files(view_sets):
    for task in ("drawer_opening", "ball_grasping"):
        spec = yaml.safe_load((REPO / "config" / "tasks" / f"{task}.yaml").read_text())
        assert view_sets[task].classes == spec["vision"]["classes"]
        targets = {
            s["controller"]["target_view"]
            for s in spec["states"]
            if "target_view" in s["controller"]
        }
        assert set(view_sets[task].goal_views) == targets
        for s in view_sets[task].view_sets.values():
            assert s.seed != s.held_out_seed and s.held_out_count > 0


def test_goal_views_written_by_the_tool_read_back(tmp_path, params, view_sets):
    tool = _tool()
    written = tool.record_goal_views(view_sets["drawer_opening"], params, tmp_path)
    assert [pathlib.Path(p).name for p, _, _ in written] == ["pregrasp"]
    path, dp, da = written[0]
    assert dp < 0.005 and da < 1.0
    view = read_goal_view(str(tmp_path), "pregrasp")
    assert view.task == "drawer_opening" and view.view_id == "pregrasp"
    assert view.frame_id == "camera_color_optical_frame" and view.depth_scale == 0.001
    assert view.color.shape == (params.camera.height, params.camera.width, 3)
    assert view.depth_mm.dtype == np.uint16 and view.depth_mm.max() > 0
    # the pre-grasp view looks at the plate ~0.2 m ahead: median depth there
    h, w = view.depth_mm.shape
    centre = view.depth_mm[h // 2 - 10 : h // 2 + 10, w // 2 - 10 : w // 2 + 10]
    assert 150 < np.median(centre[centre > 0]) < 300
    # the stored pose is where the recorder put the camera, in wam/base_link
    capture = ViewCapture(World(params, "drawer", seed=tool.GOAL_WORLD_SEED))
    try:
        s = view_sets["drawer_opening"].view_sets["pregrasp_view"]
        expected = capture.front_frame_in_base() @ s.centre_pose()
    finally:
        capture.close()
    dp, da = pose_error(view.T_base_camera, expected)
    assert dp < 0.005 and math.degrees(da) < 1.0
    assert np.allclose(view.K, [[615, 0, 319.5], [0, 615, 239.5], [0, 0, 1]])
    # writing again replaces the view atomically, leaving no temporary directories
    tool.record_goal_views(view_sets["drawer_opening"], params, tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["pregrasp"]


def test_bad_view_set_file_names_file_and_key(tmp_path):
    data = yaml.safe_load(VIEW_SETS.read_text())
    data["tasks"]["drawer_opening"]["classes"]["drawer_far"]["radius_typo"] = 1.0
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump(data))
    with pytest.raises(
        ConfigError, match=r"bad.yaml: key 'tasks.drawer_opening.classes.drawer_far.radius_typo'"
    ):
        load_view_sets(bad)
    data = yaml.safe_load(VIEW_SETS.read_text())
    data["tasks"]["ball_grasping"]["classes"]["top_down"]["kind"] = "cube"
    bad.write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError, match=r"top_down.kind' = 'cube'"):
        load_view_sets(bad)


def test_a_set_may_label_its_views_with_another_sets_class(view_sets):
    drawer = view_sets["drawer_opening"]
    near = drawer.view_sets["drawer_near_off_axis"]
    assert near.label == "drawer_far"  # the set keeps its own key in view_sets
    assert drawer.classes == ["drawer_far", "pregrasp_view", "front_plate_view"]
    assert drawer.view_sets["drawer_far"].label == "drawer_far"


def test_off_axis_sets_keep_every_view_beyond_their_minimum_angle(view_sets):
    near = view_sets["drawer_opening"].view_sets["drawer_near_off_axis"]
    centre = near.eye - near.target
    centre /= np.linalg.norm(centre)
    angles = []
    for T in sample_poses(near, 200, seed=5):
        # the eye lies on the sampled direction from the (jittered) target: measure the
        # direction from the nominal target, which the target jitter blurs by a few degrees
        d = T[:3, 3] - near.target
        angles.append(math.degrees(math.acos(np.clip(d @ centre / np.linalg.norm(d), -1, 1))))
    assert min(angles) > near.min_off_axis_deg - 12  # 0.04 m jitter at >= 0.16 m: < 14 deg
    assert np.median(angles) > near.min_off_axis_deg
    assert max(angles) < math.hypot(near.azimuth_deg, near.elevation_deg) + 15


def test_bad_class_reference_and_off_axis_minimum_are_refused(tmp_path):
    def refused(edit, match):
        data = yaml.safe_load(VIEW_SETS.read_text())
        edit(data["tasks"]["drawer_opening"]["classes"])
        bad = tmp_path / "bad.yaml"
        bad.write_text(yaml.safe_dump(data))
        with pytest.raises(ConfigError, match=match):
            load_view_sets(bad)

    def unknown_class(classes):
        classes["drawer_near_off_axis"]["class"] = "drawer_near"

    def class_of_a_borrowing_set(classes):
        classes["pregrasp_view"]["class"] = "drawer_near_off_axis"

    def minimum_beyond_the_box(classes):
        classes["drawer_near_off_axis"]["min_off_axis_deg"] = 47.0

    refused(unknown_class, r"drawer_near_off_axis.class' = 'drawer_near'")
    refused(class_of_a_borrowing_set, r"pregrasp_view.class' = 'drawer_near_off_axis'")
    refused(minimum_beyond_the_box, r"drawer_near_off_axis.min_off_axis_deg' = 47.0")


def test_recorded_bags_are_read_by_the_vision_reader(tmp_path, params, view_sets):
    from tqdm import tqdm

    from online_behavior_selection.vision.bag_io import read_labelled_images

    tool = _tool()
    task = view_sets["ball_grasping"]
    labels = {}
    for split in ("train", "held_out"):
        bag = tmp_path / f"{split}.bag"
        with tqdm(disable=True) as bar:
            counts, _ = tool.record_split(task, params, split, str(bag), 2, None, bar)
        assert counts == {label: 2 for label in task.classes}
        samples = list(read_labelled_images([str(bag)]))
        assert [s.label for s in samples] == [c for c in task.classes for _ in range(2)]
        assert all(s.image.shape == (480, 640, 3) and s.image.dtype == np.uint8 for s in samples)
        labels[split] = samples
    # held-out views come from other seeds: other poses, other worlds, other images
    for a, b in zip(labels["train"], labels["held_out"], strict=True):
        assert not np.array_equal(a.image, b.image)


def test_simulator_plugs_into_the_vision_recorder(tmp_path):
    from online_behavior_selection.simulation.view_capture import sim_renderer
    from online_behavior_selection.vision.bag_io import read_labelled_images
    from online_behavior_selection.vision.record import record_rendered_views

    render, randomize = sim_renderer({"world_task": "drawer"})
    try:
        # in wam/base_link: about the pre-grasp view of the nominal cabinet
        spec = {"label": "pregrasp_view", "kind": "sphere", "count": 3, "radius_m": 0.01}
        spec.update(eye=[0.83, 0.0, 0.145], target=[1.03, 0.0, 0.145], randomize_scene=True)
        bag = tmp_path / "views.bag"
        counts = record_rendered_views(render, [spec], str(bag), 0, randomize)
    finally:
        render.capture.close()
    assert counts == {"pregrasp_view": 3}
    images = [s.image for s in read_labelled_images([str(bag)])]
    assert len(images) == 3 and all(image.any() for image in images)
