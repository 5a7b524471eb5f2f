"""Rigid-body helpers: quaternions (x, y, z, w, the order of geometry_msgs/Quaternion), rotation
matrices and vectors, 4x4 homogeneous transforms, and camera poses (optical frame: z forward,
y = image down). One module for the robot side, the vision tools and the simulator alike."""

from __future__ import annotations

import math

import cv2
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


def transform(rotation, translation) -> np.ndarray:
    """4x4 homogeneous transform of a 3x3 rotation and a translation."""
    T = np.eye(4)
    T[:3, :3] = rotation
    T[:3, 3] = np.asarray(translation, float)
    return T


def rotation_from_rotvec(rotvec) -> np.ndarray:
    """3x3 rotation of a rotation vector (axis * angle in rad)."""
    R, _ = cv2.Rodrigues(np.asarray(rotvec, float).reshape(3, 1))
    return R


def rotation_about(axis, angle) -> np.ndarray:
    """3x3 rotation by `angle` rad about `axis` (any length but zero)."""
    axis = np.asarray(axis, float)
    return rotation_from_rotvec(axis / np.linalg.norm(axis) * angle)


def rotation_error(R_current, R_target) -> np.ndarray:
    """Rotation vector (in the frame both are given in) turning R_current into R_target."""
    rotvec, _ = cv2.Rodrigues(R_target @ R_current.T)
    return rotvec.ravel()


def view_is_degenerate(eye, target, up) -> bool:
    """True when eye and target coincide or the view direction is parallel to `up`, where
    look_at has to make up the image roll."""
    z = np.asarray(target, float) - np.asarray(eye, float)
    n = np.linalg.norm(z)
    return bool(n < 1e-9 or np.linalg.norm(np.cross(z / n, np.asarray(up, float))) < 1e-9)


def look_at(eye, target, up=(0.0, 0.0, 1.0)) -> np.ndarray:
    """Pose of an optical camera frame at `eye` looking at `target` (z toward it), image 'up'
    toward `up` (y, image down, opposite to it). Looking along `up`, any perpendicular image x
    will do (view_is_degenerate tells)."""
    eye, target, up = (np.asarray(v, float) for v in (eye, target, up))
    z = target - eye
    z /= np.linalg.norm(z)
    x = np.cross(z, up)
    if np.linalg.norm(x) < 1e-9:
        x = np.cross(z, [1.0, 0.0, 0.0] if abs(z[0]) < 0.9 else [0.0, 1.0, 0.0])
    x /= np.linalg.norm(x)
    return transform(np.column_stack([x, np.cross(z, x), z]), eye)
