"""Camera helpers: pinhole intrinsics, projection, pose noise (the rigid-body helpers, transform,
rotation_from_rotvec, look_at, are common/geometry.py's)."""

from __future__ import annotations

import numpy as np

from ..common.geometry import rotation_from_rotvec, transform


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
