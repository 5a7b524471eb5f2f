"""Quaternions and rotation matrices, against Rodrigues' formula as an independent oracle."""

import math
from types import SimpleNamespace

import numpy as np
import pytest

from online_behavior_selection.common.geometry import (
    matrix_to_quaternion,
    pose_matrix,
    quaternion_to_matrix,
)


def rodrigues(axis, angle):
    k = np.asarray(axis, float) / np.linalg.norm(axis)
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K


AXIS_ANGLES = [
    ((1, 0, 0), 0.3),
    ((0, 1, 0), -1.2),
    ((0, 0, 1), math.pi),  # 180°: trace -1, the case Shepperd's method is for
    ((1, 1, 0), math.pi - 1e-9),
    ((0.2, -0.5, 0.8), 2.5),
    ((1, 2, 3), 0.0),
]


@pytest.mark.parametrize(("axis", "angle"), AXIS_ANGLES)
def test_quaternion_to_matrix_is_the_rotation_about_its_axis(axis, angle):
    k = np.asarray(axis, float) / np.linalg.norm(axis)
    x, y, z = k * math.sin(angle / 2)
    R = quaternion_to_matrix(x, y, z, math.cos(angle / 2))
    np.testing.assert_allclose(R, rodrigues(axis, angle), atol=1e-12)
    # a scaled quaternion is the same rotation
    np.testing.assert_allclose(
        quaternion_to_matrix(3 * x, 3 * y, 3 * z, 3 * math.cos(angle / 2)), R
    )


@pytest.mark.parametrize(("axis", "angle"), AXIS_ANGLES)
def test_matrix_to_quaternion_inverts_it(axis, angle):
    R = rodrigues(axis, angle)
    q = matrix_to_quaternion(R)
    assert math.isclose(np.linalg.norm(q), 1.0, abs_tol=1e-12)
    np.testing.assert_allclose(quaternion_to_matrix(*q), R, atol=1e-9)


@pytest.mark.parametrize("q", [(0, 0, 0, 0), (math.nan, 0, 0, 1), (math.inf, 0, 0, 1)])
def test_a_quaternion_without_direction_is_refused(q):
    with pytest.raises(ValueError, match="invalid quaternion"):
        quaternion_to_matrix(*q)


def test_pose_matrix_reads_poses_and_transforms():
    s = math.sin(0.25)
    q = SimpleNamespace(x=0.0, y=0.0, z=s, w=math.cos(0.25))
    pose = SimpleNamespace(position=SimpleNamespace(x=1.0, y=2.0, z=3.0), orientation=q)
    transform = SimpleNamespace(translation=pose.position, rotation=q)
    expected = np.eye(4)
    expected[:3, :3], expected[:3, 3] = rodrigues((0, 0, 1), 0.5), (1, 2, 3)
    np.testing.assert_allclose(pose_matrix(pose), expected, atol=1e-12)
    np.testing.assert_allclose(pose_matrix(transform), expected, atol=1e-12)
