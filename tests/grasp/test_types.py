"""Tests for rtg.grasp.types."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from rtg.errors import InputError
from rtg.grasp.types import PANDA_MAX_WIDTH, GripperPose, ImageGrasp, wrap_angle


@settings(max_examples=200, deadline=None)
@given(st.floats(-50.0, 50.0, allow_nan=False))
def test_wrap_angle_range_and_equivalence(theta: float) -> None:
    w = wrap_angle(theta)
    assert -np.pi / 2 <= w < np.pi / 2
    k = (theta - w) / np.pi
    assert abs(k - round(k)) < 1e-9


def test_wrap_angle_boundaries() -> None:
    assert wrap_angle(np.pi / 2) == pytest.approx(-np.pi / 2)
    assert wrap_angle(-np.pi / 2) == pytest.approx(-np.pi / 2)
    assert wrap_angle(0.3 + np.pi) == pytest.approx(0.3)
    arr = wrap_angle(np.array([0.0, np.pi, 3 * np.pi / 2]))
    np.testing.assert_allclose(arr, [0.0, 0.0, -np.pi / 2], atol=1e-12)


def test_image_grasp_validation_and_array() -> None:
    g = ImageGrasp(10, 20.5, 0.7, np.pi - 0.1)
    assert g.theta == pytest.approx(-0.1)
    np.testing.assert_allclose(g.to_array(), [10, 20.5, 0.7, -0.1])
    assert ImageGrasp.from_array(g.to_array()) == g
    with pytest.raises(InputError, match="z"):
        ImageGrasp(1, 2, 0.0, 0.0)
    with pytest.raises(InputError, match="u"):
        ImageGrasp(float("nan"), 2, 0.5, 0.0)
    with pytest.raises(InputError, match="shape"):
        ImageGrasp.from_array([1, 2, 3])


def test_gripper_pose_rotation_transform() -> None:
    quat = Rotation.from_euler("xyz", [0.3, -0.2, 1.1]).as_quat()
    pose = GripperPose([0.1, 0.2, 0.3], quat * 2.0, width=0.05)
    R = pose.rotation
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(pose.quaternion), 1.0)
    T = pose.transform
    np.testing.assert_allclose(T[:3, :3], R)
    np.testing.assert_allclose(T[:3, 3], [0.1, 0.2, 0.3])
    np.testing.assert_allclose(pose.approach, R[:, 2])
    np.testing.assert_allclose(pose.jaw_axis, R[:, 1])
    back = GripperPose.from_transform(T, width=0.05)
    assert back.allclose(pose, atol=1e-12)
    assert not pose.position.flags.writeable


def test_gripper_pose_top_down_quaternion_matches_panda_convention() -> None:
    # interfaces.md: top-down grasp with jaws along world y is quaternion (1, 0, 0, 0) (x, y, z, w).
    pose = GripperPose([0.5, 0.0, 0.5], [1.0, 0.0, 0.0, 0.0])
    np.testing.assert_allclose(pose.approach, [0, 0, -1], atol=1e-12)
    np.testing.assert_allclose(np.abs(pose.jaw_axis), [0, 1, 0], atol=1e-12)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"position": [0, 0], "quaternion": [0, 0, 0, 1]}, "position"),
        ({"position": [0, 0, np.inf], "quaternion": [0, 0, 0, 1]}, "position"),
        ({"position": [0, 0, 0], "quaternion": [0, 0, 0, 0]}, "quaternion"),
        ({"position": [0, 0, 0], "quaternion": [0, 0, 0, 1], "frame": "base"}, "frame"),
        ({"position": [0, 0, 0], "quaternion": [0, 0, 0, 1], "width": PANDA_MAX_WIDTH + 0.01}, "width"),
        ({"position": [0, 0, 0], "quaternion": [0, 0, 0, 1], "width": 0.0}, "width"),
    ],
)
def test_gripper_pose_validation(kwargs: dict, match: str) -> None:
    with pytest.raises(InputError, match=match):
        GripperPose(**kwargs)
