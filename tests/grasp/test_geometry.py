"""Tests for rtg.grasp.geometry: round trips, jaw width, projection against closed forms."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from rtg.camera import backproject_pixels, project_points
from rtg.errors import GraspError, InputError
from rtg.grasp.geometry import image_grasp_to_pose, jaw_width_px, pose_to_image_grasp
from rtg.grasp.types import GripperPose, wrap_angle

K = np.array([[525.0, 0.0, 319.5], [0.0, 525.0, 239.5], [0.0, 0.0, 1.0]])
K_ANISO = np.array([[500.0, 0.0, 300.0], [0.0, 560.0, 250.0], [0.0, 0.0, 1.0]])


def _camera_to_world(seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    T = np.eye(4)
    T[:3, :3] = Rotation.random(random_state=seed).as_matrix()
    T[:3, 3] = rng.uniform(-1, 1, 3)
    return T


grasps = st.tuples(
    st.floats(0.0, 639.0), st.floats(0.0, 479.0), st.floats(0.2, 2.0), st.floats(-np.pi / 2, np.pi / 2 - 1e-6)
)


@settings(max_examples=100, deadline=None)
@given(grasps, st.integers(0, 2**31 - 1), st.sampled_from([K, K_ANISO]))
def test_image_grasp_round_trip_world(g: tuple, seed: int, Kmat: np.ndarray) -> None:
    T = _camera_to_world(seed)
    pose = image_grasp_to_pose(np.array(g), Kmat, T, width=0.06)
    assert pose.frame == "world"
    assert pose.width == 0.06
    back = pose_to_image_grasp(pose, Kmat, T)
    np.testing.assert_allclose(back[:3], g[:3], rtol=0, atol=1e-7)
    dtheta = wrap_angle(back[3] - g[3])
    assert abs(dtheta) < 1e-7


@settings(max_examples=100, deadline=None)
@given(grasps, st.sampled_from([K, K_ANISO]))
def test_pose_in_camera_frame_properties(g: tuple, Kmat: np.ndarray) -> None:
    u, v, z, theta = g
    pose = image_grasp_to_pose(np.array(g), Kmat)
    assert pose.frame == "camera"
    R = pose.rotation
    np.testing.assert_allclose(R[:, 2], [0, 0, 1], atol=1e-12)  # approach = optical axis
    assert abs(R[2, 1]) < 1e-12  # jaw axis in the image plane
    np.testing.assert_allclose(pose.position[2], z, rtol=1e-12)
    # Independent check: the jaw endpoints, projected, lie along image angle theta around (u, v).
    ends = pose.position + np.outer([-0.02, 0.02], pose.jaw_axis)
    uv = project_points(ends, Kmat)
    np.testing.assert_allclose(uv.mean(axis=0), [u, v], atol=1e-6)
    d = uv[1] - uv[0]
    assert abs(wrap_angle(np.arctan2(d[1], d[0]) - theta)) < 1e-7


@settings(max_examples=100, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_pose_round_trip_for_optical_axis_poses(seed: int) -> None:
    # A world pose whose approach is the optical axis survives pose -> image grasp -> pose.
    rng = np.random.default_rng(seed)
    T = _camera_to_world(seed)
    g = np.array([rng.uniform(0, 640), rng.uniform(0, 480), rng.uniform(0.3, 1.5), rng.uniform(-1.5, 1.5)])
    pose = image_grasp_to_pose(g, K, T)
    again = image_grasp_to_pose(pose_to_image_grasp(pose, K, T), K, T)
    assert again.allclose(pose, atol=1e-8)


def test_theta_and_theta_plus_pi_give_same_pose_up_to_jaw_flip() -> None:
    a = image_grasp_to_pose(np.array([300.0, 200.0, 0.7, 0.4]), K)
    b = image_grasp_to_pose(np.array([300.0, 200.0, 0.7, 0.4 + np.pi]), K)
    assert a.allclose(b, atol=1e-12)  # theta is wrapped, so both are the same grasp


def test_known_pose_top_down_camera() -> None:
    # Camera looking straight down from 0.7 m: world z up, camera z = -world z, camera x = world x.
    T = np.eye(4)
    T[:3, :3] = np.diag([1.0, -1.0, -1.0])
    T[:3, 3] = [0.5, 0.0, 1.1]
    pose = image_grasp_to_pose(np.array([319.5, 239.5, 0.7, np.pi / 2 - 1e-12]), K, T)
    np.testing.assert_allclose(pose.position, [0.5, 0.0, 0.4], atol=1e-12)
    np.testing.assert_allclose(pose.approach, [0, 0, -1], atol=1e-9)
    np.testing.assert_allclose(np.abs(pose.jaw_axis), [0, 1, 0], atol=1e-9)  # image v axis = world -y


def test_project_backproject_inverse() -> None:
    rng = np.random.default_rng(0)
    pts = np.column_stack([rng.uniform(-0.5, 0.5, (50, 2)), rng.uniform(0.2, 2.0, 50)])
    for Kmat in (K, K_ANISO):
        uv = project_points(pts, Kmat)
        np.testing.assert_allclose(uv[:, 0], Kmat[0, 0] * pts[:, 0] / pts[:, 2] + Kmat[0, 2])
        np.testing.assert_allclose(backproject_pixels(uv, pts[:, 2], Kmat), pts, atol=1e-12)
    assert project_points(pts[0], K).shape == (2,)
    assert backproject_pixels(np.array([1.0, 2.0]), 0.5, K).shape == (3,)
    with pytest.raises(GraspError):
        project_points(np.array([0.0, 0.0, -1.0]), K)


def test_jaw_width_px() -> None:
    assert jaw_width_px(0.08, 0.7, K) == pytest.approx(0.08 * 525 / 0.7)
    # Independent: project the two open fingertips of a pose at depth z.
    pose = image_grasp_to_pose(np.array([320.0, 240.0, 0.7, 0.0]), K)
    ends = pose.position + np.outer([-0.04, 0.04], pose.jaw_axis)
    uv = project_points(ends, K)
    assert np.linalg.norm(uv[1] - uv[0]) == pytest.approx(jaw_width_px(0.08, 0.7, K), rel=1e-12)
    np.testing.assert_allclose(jaw_width_px(0.05, np.array([0.5, 1.0]), K), [52.5, 26.25])
    with pytest.raises(GraspError):
        jaw_width_px(0.05, 0.0, K)


def test_bad_inputs() -> None:
    with pytest.raises(InputError, match="K"):
        image_grasp_to_pose(np.array([1.0, 2.0, 0.5, 0.0]), np.eye(2))
    with pytest.raises(InputError, match="T_world_cam"):
        image_grasp_to_pose(np.array([1.0, 2.0, 0.5, 0.0]), K, np.ones((4, 4)))
    pose = GripperPose([0, 0, 1.0], [0, 0, 0, 1])
    with pytest.raises(InputError, match="T_world_cam"):
        pose_to_image_grasp(pose, K, None)
    behind = GripperPose([0, 0, -1.0], [0, 0, 0, 1], frame="camera")
    with pytest.raises(GraspError):
        pose_to_image_grasp(behind, K)
    # Jaw axis along the optical axis: image angle undefined.
    R = np.column_stack([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])
    Tm = np.eye(4)
    Tm[:3, :3] = R
    Tm[:3, 3] = [0.0, 0.0, 1.0]
    along = GripperPose.from_transform(Tm, frame="camera")
    with pytest.raises(GraspError, match="jaw axis"):
        pose_to_image_grasp(along, K)
