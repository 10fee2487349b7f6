"""rtg.camera: intrinsics and depth checks, back-projection of pixels and of whole images."""

from __future__ import annotations

import numpy as np
import pytest

from rtg.camera import (
    Intrinsics,
    backproject_image,
    backproject_pixels,
    check_depth,
    check_intrinsics,
    check_intrinsics_for_image,
    valid_mask,
)
from rtg.errors import InputError

K = np.array([[500.0, 0.0, 31.5], [0.0, 480.0, 23.5], [0.0, 0.0, 1.0]])


def test_backproject_image_reprojects_to_the_pixel():
    rng = np.random.default_rng(0)
    depth = rng.uniform(0.3, 2.0, size=(48, 64)).astype(np.float32)
    depth[3, 5] = np.nan
    depth[7, 9] = 0.0
    p = backproject_image(depth, K)
    assert p.shape == (48, 64, 3) and p.dtype == np.float32
    assert np.all(np.isnan(p[3, 5])) and np.all(np.isnan(p[7, 9]))
    ok = np.isfinite(p[..., 2])
    u = K[0, 0] * p[..., 0] / p[..., 2] + K[0, 2]
    v = K[1, 1] * p[..., 1] / p[..., 2] + K[1, 2]
    vv, uu = np.mgrid[0:48, 0:64]
    np.testing.assert_allclose(u[ok], uu[ok], atol=1e-3)
    np.testing.assert_allclose(v[ok], vv[ok], atol=1e-3)
    np.testing.assert_allclose(p[..., 2][ok], depth[ok])


def test_backproject_image_agrees_with_backproject_pixels():
    rng = np.random.default_rng(1)
    depth = rng.uniform(0.3, 2.0, size=(24, 32)).astype(np.float32)
    vv, uu = np.mgrid[0:24, 0:32]
    uv = np.column_stack([uu.ravel(), vv.ravel()]).astype(np.float64)
    pts = backproject_pixels(uv, depth.ravel().astype(np.float64), K)
    np.testing.assert_allclose(backproject_image(depth, K).reshape(-1, 3), pts, rtol=1e-5, atol=1e-6)
    assert backproject_pixels(np.array([1.0, 2.0]), 0.5, K).shape == (3,)


def test_check_depth_marks_missing_pixels_and_copies():
    d = np.full((10, 12, 1), 0.7, np.float64)
    d[0, 0, 0], d[1, 1, 0], d[2, 2, 0], d[3, 3, 0] = 0.0, -1.0, np.inf, np.nan
    out = check_depth(d)
    assert out.shape == (10, 12) and out.dtype == np.float32
    assert np.isnan(out[[0, 1, 2, 3], [0, 1, 2, 3]]).all() and np.isfinite(out).sum() == 120 - 4
    assert not np.shares_memory(out, d)
    np.testing.assert_array_equal(valid_mask(out), np.isfinite(out))


def test_checks_name_the_argument():
    with pytest.raises(InputError, match="depth: expected shape"):
        check_depth(np.zeros((4, 5, 1), np.float32))
    with pytest.raises(InputError, match="floating dtype"):
        check_depth(np.zeros((40, 50), np.uint16))
    with pytest.raises(InputError, match="depth"):
        check_depth([[1.0]])
    with pytest.raises(InputError, match="K: expected shape"):
        check_intrinsics(np.eye(4))
    with pytest.raises(InputError, match="fx, fy > 0"):
        check_intrinsics(np.diag([0.0, 1.0, 1.0]))
    with pytest.raises(InputError, match="cam: expected finite"):
        check_intrinsics(np.array([[1.0, 0, 0], [0, 1, 0], [0, 0, 2]]), "cam")
    with pytest.raises(InputError, match="K: expected a"):
        check_intrinsics("not a matrix")


def test_check_intrinsics_for_image():
    np.testing.assert_array_equal(check_intrinsics_for_image(K, (48, 64)), K)
    with pytest.raises(InputError, match="principal point"):
        check_intrinsics_for_image(K, (20, 64))
    with pytest.raises(InputError, match="calibrated for 64x40"):
        check_intrinsics_for_image(Intrinsics(K, 64, 40, "k.json"), (48, 64))
