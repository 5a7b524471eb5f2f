"""IBVS goal views on disk (read by the C++ controllers; keep the format exactly):

    <views_dir>/<view_id>/color.png   8-bit BGR
    <views_dir>/<view_id>/depth.png   16-bit, millimetres, aligned to colour (0 = no depth)
    <views_dir>/<view_id>/view.yml    cv2.FileStorage: width, height, K (3x3 float64),
                                      T_base_camera (4x4 float64, camera optical frame in
                                      wam/base_link at recording), depth_scale (0.001 m/unit),
                                      frame_id, task, view_id

A view is written to a temporary directory beside the target and renamed into place, so a
view directory that exists is complete.
"""

from __future__ import annotations

import os
import re
import shutil
import tempfile
from dataclasses import dataclass

import cv2
import numpy as np

from .errors import VisionDataError

DEPTH_SCALE = 0.001
VIEW_ID_PATTERN = re.compile(r"^[A-Za-z0-9_.-]+$")


@dataclass
class GoalView:
    color: np.ndarray  # HxWx3 uint8 BGR
    depth_mm: np.ndarray  # HxW uint16
    K: np.ndarray  # 3x3
    T_base_camera: np.ndarray  # 4x4
    task: str
    view_id: str
    frame_id: str = "camera_color_optical_frame"
    depth_scale: float = DEPTH_SCALE


def _check(view: GoalView) -> None:
    if not VIEW_ID_PATTERN.match(view.view_id or ""):
        raise VisionDataError(f"goal view: view_id {view.view_id!r} is not a plain name")
    c, d = view.color, view.depth_mm
    if not (isinstance(c, np.ndarray) and c.dtype == np.uint8 and c.ndim == 3 and c.shape[2] == 3):
        raise VisionDataError(f"goal view {view.view_id}: color must be HxWx3 uint8 BGR")
    if not (isinstance(d, np.ndarray) and d.dtype == np.uint16 and d.shape == c.shape[:2]):
        raise VisionDataError(
            f"goal view {view.view_id}: depth must be uint16 mm of the colour's size {c.shape[:2]}"
        )
    if np.asarray(view.K).shape != (3, 3) or np.asarray(view.T_base_camera).shape != (4, 4):
        raise VisionDataError(f"goal view {view.view_id}: K must be 3x3 and T_base_camera 4x4")


def write_goal_view(views_dir: str, view: GoalView) -> str:
    """Write (or replace) <views_dir>/<view_id>/ atomically; returns that directory."""
    _check(view)
    os.makedirs(views_dir, exist_ok=True)
    target = os.path.join(views_dir, view.view_id)
    tmp = tempfile.mkdtemp(prefix=f".{view.view_id}.", dir=views_dir)
    try:
        if not cv2.imwrite(os.path.join(tmp, "color.png"), view.color):
            raise VisionDataError(f"{tmp}/color.png: cannot write")
        if not cv2.imwrite(os.path.join(tmp, "depth.png"), view.depth_mm):
            raise VisionDataError(f"{tmp}/depth.png: cannot write")
        fs = cv2.FileStorage(os.path.join(tmp, "view.yml"), cv2.FILE_STORAGE_WRITE)
        fs.write("width", int(view.color.shape[1]))
        fs.write("height", int(view.color.shape[0]))
        fs.write("K", np.asarray(view.K, np.float64))
        fs.write("T_base_camera", np.asarray(view.T_base_camera, np.float64))
        fs.write("depth_scale", float(view.depth_scale))
        fs.write("frame_id", view.frame_id)
        fs.write("task", view.task)
        fs.write("view_id", view.view_id)
        fs.release()
        os.chmod(tmp, 0o755)  # mkdtemp makes 0700
        if os.path.isdir(target):  # replace: move the old one aside, then swap in the new one
            old = tempfile.mkdtemp(prefix=f".{view.view_id}.old.", dir=views_dir)
            os.replace(target, os.path.join(old, "view"))
            os.replace(tmp, target)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.replace(tmp, target)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return target


def read_goal_view(views_dir: str, view_id: str) -> GoalView:
    directory = os.path.join(views_dir, view_id)
    yml = os.path.join(directory, "view.yml")
    if not os.path.isfile(yml):
        raise VisionDataError(f"{yml}: goal view not found")
    fs = cv2.FileStorage(yml, cv2.FILE_STORAGE_READ)
    try:

        def node(key):
            n = fs.getNode(key)
            if n.empty():
                raise VisionDataError(f"{yml}: key '{key}' missing")
            return n

        width, height = int(node("width").real()), int(node("height").real())
        K, T = node("K").mat(), node("T_base_camera").mat()
        depth_scale = node("depth_scale").real()
        frame_id, task = node("frame_id").string(), node("task").string()
        stored_id = node("view_id").string()
    finally:
        fs.release()
    if K is None or K.shape != (3, 3) or T is None or T.shape != (4, 4):
        raise VisionDataError(f"{yml}: K must be 3x3 and T_base_camera 4x4")
    color = cv2.imread(os.path.join(directory, "color.png"), cv2.IMREAD_COLOR)
    depth = cv2.imread(os.path.join(directory, "depth.png"), cv2.IMREAD_UNCHANGED)
    if color is None or color.shape[:2] != (height, width):
        raise VisionDataError(f"{directory}/color.png: missing or not {width}x{height}")
    if depth is None or depth.dtype != np.uint16 or depth.shape != (height, width):
        raise VisionDataError(f"{directory}/depth.png: missing or not 16-bit {width}x{height}")
    return GoalView(color, depth, K, T, task, stored_id, frame_id, depth_scale)
