"""Rotations: quaternions (x, y, z, w, the order of geometry_msgs/Quaternion) and matrices."""

from __future__ import annotations

import math

import numpy as np


def quaternion_to_matrix(x, y, z, w) -> np.ndarray:
    """3x3 rotation matrix of a quaternion, normalised first; ValueError if it has no direction
    (zero, or not finite), which a message from a faulty publisher may carry."""
    n = math.sqrt(x * x + y * y + z * z + w * w)
    if not math.isfinite(n) or n < 1e-9:
        raise ValueError(f"invalid quaternion ({x}, {y}, {z}, {w})")
    x, y, z, w = x / n, y / n, z / n, w / n
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def matrix_to_quaternion(R) -> tuple[float, float, float, float]:
    """(x, y, z, w) of a rotation matrix (Shepperd's method: no loss of precision near 180°)."""
    m = np.asarray(R, float)
    trace = np.trace(m)
    if trace > 0:
        s = 2.0 * np.sqrt(trace + 1.0)
        w, x = 0.25 * s, (m[2, 1] - m[1, 2]) / s
        y, z = (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s
    else:
        i = int(np.argmax(np.diag(m)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * np.sqrt(1.0 + m[i, i] - m[j, j] - m[k, k])
        q = [0.0, 0.0, 0.0]
        q[i] = 0.25 * s
        q[j] = (m[j, i] + m[i, j]) / s
        q[k] = (m[k, i] + m[i, k]) / s
        w = (m[k, j] - m[j, k]) / s
        x, y, z = q
    return (float(x), float(y), float(z), float(w))


def transform_matrix(translation, quaternion) -> np.ndarray:
    """4x4 homogeneous transform of a translation (x, y, z) and a quaternion (x, y, z, w)."""
    T = np.eye(4)
    T[:3, :3] = quaternion_to_matrix(*quaternion)
    T[:3, 3] = translation
    return T


def pose_matrix(pose) -> np.ndarray:
    """4x4 transform of anything shaped like geometry_msgs/Pose (position, orientation) or
    geometry_msgs/Transform (translation, rotation): rospy and rosbags messages alike."""
    p = pose.position if hasattr(pose, "position") else pose.translation
    q = pose.orientation if hasattr(pose, "orientation") else pose.rotation
    return transform_matrix((p.x, p.y, p.z), (q.x, q.y, q.z, q.w))
