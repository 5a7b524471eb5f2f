"""IBVS goal views: exact file format (read back with plain OpenCV), round trip, replacement."""

import os

import cv2
import numpy as np
import pytest

from online_behavior_selection.common.geometry import look_at
from online_behavior_selection.vision.errors import VisionDataError
from online_behavior_selection.vision.geometry import intrinsics
from online_behavior_selection.vision.views import GoalView, read_goal_view, write_goal_view


def make_view(view_id="pre_grasp", value=100):
    rng = np.random.default_rng(value)
    colour = rng.integers(0, 256, (480, 640, 3), dtype=np.uint8)
    depth = rng.integers(0, 4000, (480, 640), dtype=np.uint16)
    T = look_at([0.5, 0.2, 0.6], [1.0, 0.0, 0.3])
    return GoalView(colour, depth, intrinsics(640, 480, 69.0), T, "drawer", view_id)


def test_round_trip_and_format_as_the_controller_reads_it(tmp_path):
    view = make_view()
    directory = write_goal_view(str(tmp_path), view)
    assert sorted(os.listdir(directory)) == ["color.png", "depth.png", "view.yml"]
    depth = cv2.imread(os.path.join(directory, "depth.png"), cv2.IMREAD_UNCHANGED)
    assert depth.dtype == np.uint16
    np.testing.assert_array_equal(depth, view.depth_mm)
    fs = cv2.FileStorage(os.path.join(directory, "view.yml"), cv2.FILE_STORAGE_READ)
    assert fs.getNode("width").real() == 640 and fs.getNode("height").real() == 480
    assert fs.getNode("K").mat().dtype == np.float64
    np.testing.assert_allclose(fs.getNode("T_base_camera").mat(), view.T_base_camera)
    assert fs.getNode("depth_scale").real() == 0.001
    assert fs.getNode("frame_id").string() == "camera_color_optical_frame"
    assert fs.getNode("task").string() == "drawer"
    assert fs.getNode("view_id").string() == "pre_grasp"
    fs.release()
    back = read_goal_view(str(tmp_path), "pre_grasp")
    np.testing.assert_array_equal(back.color, view.color)
    np.testing.assert_allclose(back.K, view.K)
    assert (back.task, back.view_id) == ("drawer", "pre_grasp")


def test_rewriting_a_view_replaces_it_completely(tmp_path):
    write_goal_view(str(tmp_path), make_view(value=1))
    write_goal_view(str(tmp_path), make_view(value=2))
    back = read_goal_view(str(tmp_path), "pre_grasp")
    np.testing.assert_array_equal(back.color, make_view(value=2).color)
    assert os.listdir(tmp_path) == ["pre_grasp"]  # no temporary directories left


def test_bad_views_and_files_are_refused(tmp_path):
    bad = make_view()
    bad.depth_mm = bad.depth_mm.astype(np.float32)
    with pytest.raises(VisionDataError, match="depth must be uint16"):
        write_goal_view(str(tmp_path), bad)
    with pytest.raises(VisionDataError, match="not a plain name"):
        write_goal_view(str(tmp_path), make_view(view_id="../escape"))
    with pytest.raises(VisionDataError, match=r"nothing/view\.yml: goal view not found"):
        read_goal_view(str(tmp_path), "nothing")
    directory = write_goal_view(str(tmp_path), make_view())
    os.unlink(os.path.join(directory, "depth.png"))
    with pytest.raises(VisionDataError, match=r"depth\.png: missing"):
        read_goal_view(str(tmp_path), "pre_grasp")
