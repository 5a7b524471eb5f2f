"""Camera-pose helpers (4x4 homogeneous transforms, camera optical frame: z forward, y down)."""

from __future__ import annotations

import cv2
import numpy as np


def transform(rotation: np.ndarray, translation) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = rotation
    T[:3, 3] = np.asarray(translation, float)
    return T


def rotation_from_rotvec(rotvec) -> np.ndarray:
    R, _ = cv2.Rodrigues(np.asarray(rotvec, float).reshape(3, 1))
    return R


def look_at(eye, target, up=(0.0, 0.0, 1.0)) -> np.ndarray:
    """Pose of an optical camera frame at `eye` looking at `target`, image 'up' toward `up`."""
    eye, target, up = (np.asarray(v, float) for v in (eye, target, up))
    z = target - eye
    z /= np.linalg.norm(z)
    x = np.cross(z, up)
    if np.linalg.norm(x) < 1e-9:  # looking along `up`: any perpendicular image x will do
        x = np.cross(z, [1.0, 0.0, 0.0] if abs(z[0]) < 0.9 else [0.0, 1.0, 0.0])
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return transform(np.column_stack([x, y, z]), eye)


def perturb_pose(T: np.ndarray, rng: np.random.Generator, position_m: float, angle_rad: float):
    """A pose drawn uniformly in a ball of `position_m` around T, rotated by <= `angle_rad`."""
    direction = rng.normal(size=3)
    direction /= np.linalg.norm(direction)
    offset = direction * position_m * rng.random() ** (1.0 / 3.0)
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    R = rotation_from_rotvec(axis * angle_rad * rng.random())
    return transform(T[:3, :3] @ R, T[:3, 3] + offset)


def project(K: np.ndarray, point_camera) -> tuple[float, float]:
    p = np.asarray(point_camera, float)
    return (K[0, 0] * p[0] / p[2] + K[0, 2], K[1, 1] * p[1] / p[2] + K[1, 2])


def intrinsics(width: int, height: int, horizontal_fov_deg: float) -> np.ndarray:
    """Pinhole K with square pixels and the principal point at the image centre."""
    f = 0.5 * width / np.tan(np.radians(horizontal_fov_deg) / 2.0)
    return np.array([[f, 0.0, width / 2.0], [0.0, f, height / 2.0], [0.0, 0.0, 1.0]])
