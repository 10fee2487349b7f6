"""The robust plane fit and surface normals against closed forms; the colour-image check."""

from __future__ import annotations

import numpy as np
import pytest

from rtg.camera import backproject_image
from rtg.detect.geometry import check_rgb, fit_table_plane, surface_normals
from rtg.errors import DetectionError, InputError
from rtg.testing.synthetic_scenes import SyntheticScene, render_scene

K = np.array([[500.0, 0.0, 31.5], [0.0, 480.0, 23.5], [0.0, 0.0, 1.0]])


def _plane_points(rng, n, normal, offset, noise=0.001):
    normal = normal / np.linalg.norm(normal)
    a = np.cross(normal, [1.0, 0.0, 0.0])
    a /= np.linalg.norm(a)
    b = np.cross(normal, a)
    st = rng.uniform(-0.4, 0.4, size=(n, 2))
    base = -offset * normal
    return base + st[:, :1] * a + st[:, 1:] * b + noise * rng.standard_normal((n, 1)) * normal


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_ransac_recovers_plane_with_outliers_and_nans(seed):
    rng = np.random.default_rng(seed)
    normal = np.array([0.1, -0.95, -0.3])
    normal /= np.linalg.norm(normal)
    offset = 0.7
    inl = _plane_points(rng, 3000, normal, offset)
    out = rng.uniform(-0.5, 0.5, size=(2000, 3)) + np.array([0, 0, 0.8])  # 40 % outliers
    pts = np.concatenate([inl, out, np.full((100, 3), np.nan)])
    plane = fit_table_plane(pts, np.random.default_rng(seed + 10), threshold_m=0.004)
    # The fitted plane is oriented towards the camera (offset > 0) and matches n·p + d = 0 up to sign.
    sign = np.sign(plane.normal @ normal)
    np.testing.assert_allclose(sign * plane.normal, normal, atol=2e-3)
    assert abs(sign * plane.offset - offset) < 1e-3
    assert plane.offset > 0
    assert 0.5 < plane.inlier_fraction < 0.7
    assert plane.rms_m < 0.0015
    again = fit_table_plane(pts, np.random.default_rng(seed + 10), threshold_m=0.004)
    np.testing.assert_array_equal(again.normal, plane.normal)


def test_plane_fit_needs_points():
    with pytest.raises(DetectionError, match="at least 50"):
        fit_table_plane(np.full((500, 3), np.nan), np.random.default_rng(0))


def test_normals_of_rendered_table_match_the_known_plane():
    scene = SyntheticScene(shapes=())
    fr = render_scene(scene)
    n = surface_normals(backproject_image(fr.depth, fr.K))
    expected = fr.T_world_cam[:3, :3].T @ np.array([0.0, 0.0, 1.0])  # table normal in the camera frame
    inner = n[2:-2, 2:-2].reshape(-1, 3)
    np.testing.assert_allclose(inner, np.broadcast_to(expected, inner.shape), atol=1e-3)


def test_input_checks_name_the_argument():
    with pytest.raises(InputError, match="rgb: expected shape"):
        check_rgb(np.zeros((40, 49, 3), np.uint8), (40, 50))
    with pytest.raises(InputError, match="uint8"):
        check_rgb(np.zeros((40, 50, 3), np.int32), (40, 50))
    assert check_rgb(np.ones((40, 50, 3), np.float32), (40, 50)).max() == 255
    assert check_rgb(np.zeros((40, 50, 4), np.uint8), (40, 50)).shape == (40, 50, 3)
