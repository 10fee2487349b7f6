"""Tests for rtg.grasp.crop.extract_crops."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import ndimage

from rtg.errors import GraspError, InputError
from rtg.grasp.crop import extract_crops, fill_depth_holes

H, W = 480, 640


def _bar_image(u: float, v: float, theta: float, half_width: float = 5.0, half_length: float = 40.0) -> np.ndarray:
    """Table at 0.70 m with a 10 px wide bar at 0.65 m through (u, v) along image angle theta."""
    vv, uu = np.mgrid[0:H, 0:W].astype(np.float64)
    du, dv = uu - u, vv - v
    along = du * np.cos(theta) + dv * np.sin(theta)
    across = -du * np.sin(theta) + dv * np.cos(theta)
    depth = np.full((H, W), 0.70, np.float32)
    depth[(np.abs(across) <= half_width) & (np.abs(along) <= half_length)] = 0.65
    return depth


def _smooth_image(seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return (0.7 + ndimage.gaussian_filter(rng.normal(0, 0.2, (H, W)), 6)).astype(np.float32)


@pytest.mark.parametrize("theta", [0.0, 0.4, -1.0, np.pi / 2 - 0.05, 2.5])
def test_bar_lies_along_the_middle_row(theta: float) -> None:
    u, v = 300.3, 210.7
    depth = _bar_image(u, v, theta)
    crop = extract_crops(depth, np.array([[u, v, 0.66, theta]]))[0, :, :, 0]
    assert crop.shape == (32, 32)
    # Middle rows (15, 16: crop centre at 15.5) carry the bar across the central 24 columns (72 px at 96).
    np.testing.assert_allclose(crop[15:17, 4:28], 0.65, atol=1e-3)
    # Rows 3 px (9 px at full resolution) away from the middle see only the table.
    np.testing.assert_allclose(crop[:12], 0.70, atol=1e-6)
    np.testing.assert_allclose(crop[20:], 0.70, atol=1e-6)
    # Beyond the bar's ends (40 px = 13.3 crop px from the centre) the middle row is table again.
    np.testing.assert_allclose(crop[15:17, :1], 0.70, atol=1e-6)
    np.testing.assert_allclose(crop[15:17, 31:], 0.70, atol=1e-6)


def test_perpendicular_grasp_sees_bar_as_column() -> None:
    u, v, theta = 320.0, 240.0, 0.3
    depth = _bar_image(u, v, theta)
    crop = extract_crops(depth, np.array([[u, v, 0.66, theta + np.pi / 2]]))[0, :, :, 0]
    np.testing.assert_allclose(crop[4:28, 15:17], 0.65, atol=1e-3)
    np.testing.assert_allclose(crop[:, :12], 0.70, atol=1e-6)


def test_theta_plus_pi_is_the_180_degree_rotated_crop() -> None:
    depth = _smooth_image(1)
    rng = np.random.default_rng(2)
    g = np.column_stack([rng.uniform(50, 590, 20), rng.uniform(50, 430, 20), np.full(20, 0.7), rng.uniform(-2, 2, 20)])
    g_flip = g.copy()
    g_flip[:, 3] += np.pi
    a = extract_crops(depth, g)
    b = extract_crops(depth, g_flip)
    # The sample points coincide; only OpenCV's 1/32-pixel interpolation weights can differ.
    np.testing.assert_allclose(b, a[:, ::-1, ::-1], atol=2e-4)


def test_matches_independent_bilinear_sampler() -> None:
    depth = _smooth_image(3)
    rng = np.random.default_rng(4)
    g = np.column_stack([rng.uniform(0, 639, 10), rng.uniform(0, 479, 10), np.full(10, 0.7), rng.uniform(-2, 2, 10)])
    crops = extract_crops(depth, g)
    half = 47.5
    rr, cc = np.mgrid[0:96, 0:96].astype(np.float64)
    for i, (u, v, _, th) in enumerate(g):
        x = u + np.cos(th) * (cc - half) - np.sin(th) * (rr - half)
        y = v + np.sin(th) * (cc - half) + np.cos(th) * (rr - half)
        full = ndimage.map_coordinates(depth.astype(np.float64), [y, x], order=1, mode="nearest")
        ref = full.reshape(32, 3, 32, 3).mean(axis=(1, 3))
        np.testing.assert_allclose(crops[i, :, :, 0], ref, atol=3e-4)


def test_constant_image_gives_constant_crops_and_border_replicates() -> None:
    depth = np.full((H, W), 0.71, np.float32)
    g = np.array([[0.0, 0.0, 0.7, 0.3], [639.0, 479.0, 0.7, -1.2], [320.0, 240.0, 0.7, 0.0]])
    crops = extract_crops(depth, g)
    assert crops.shape == (3, 32, 32, 1) and crops.dtype == np.float32
    np.testing.assert_allclose(crops, 0.71, atol=1e-6)


def test_grasps_outside_the_image_raise() -> None:
    depth = np.full((H, W), 0.7, np.float32)
    for bad in ([-1.0, 10.0, 0.7, 0.0], [10.0, 480.5, 0.7, 0.0], [640.0, 10.0, 0.7, 0.0]):
        with pytest.raises(GraspError, match="outside"):
            extract_crops(depth, np.array([[100.0, 100.0, 0.7, 0.0], bad]))


def test_bad_inputs_raise() -> None:
    depth = np.full((H, W), 0.7, np.float32)
    with pytest.raises(InputError, match="grasps"):
        extract_crops(depth, np.zeros((3, 3)))
    with pytest.raises(InputError, match="grasps"):
        extract_crops(depth, np.array([[np.nan, 1.0, 0.7, 0.0]]))
    with pytest.raises(InputError, match="depth"):
        extract_crops(depth[None], np.zeros((1, 4)))
    with pytest.raises(InputError, match="out_size"):
        extract_crops(depth, np.array([[10.0, 10.0, 0.7, 0.0]]), out_size=100)


def test_other_sizes_and_empty_batch() -> None:
    depth = _smooth_image(5)
    g = np.array([[300.0, 200.0, 0.7, 0.5]])
    full = extract_crops(depth, g, crop_size=96, out_size=96)
    small = extract_crops(depth, g, crop_size=96, out_size=32)
    np.testing.assert_allclose(small[0, :, :, 0], full[0, :, :, 0].reshape(32, 3, 32, 3).mean(axis=(1, 3)), atol=1e-6)
    odd = extract_crops(depth, g, crop_size=50, out_size=20)
    assert odd.shape == (1, 20, 20, 1)
    assert extract_crops(depth, np.zeros((0, 4))).shape == (0, 32, 32, 1)


def test_holes_are_filled_with_nearest_valid_depth() -> None:
    depth = np.full((H, W), 0.7, np.float32)
    depth[:, 320:] = 0.6
    holes = depth.copy()
    holes[100:140, 100:110] = np.nan  # inside the 0.7 region, far from the step
    holes[300:310, 500:520] = 0.0  # inside the 0.6 region
    filled = fill_depth_holes(holes)
    np.testing.assert_array_equal(filled, depth)
    g = np.array([[105.0, 120.0, 0.7, 0.0], [510.0, 305.0, 0.7, 1.0]])
    np.testing.assert_allclose(extract_crops(holes, g), extract_crops(depth, g), atol=0)
    with pytest.raises(InputError):
        fill_depth_holes(np.full((4, 4), np.nan))


def test_many_grasps_match_one_at_a_time() -> None:
    # More grasps than one internal block (256): every crop equals the crop computed alone.
    depth = _smooth_image(6)
    rng = np.random.default_rng(7)
    n = 600
    g = np.column_stack([rng.uniform(0, 639, n), rng.uniform(0, 479, n), np.full(n, 0.7), rng.uniform(-2, 2, n)])
    batch = extract_crops(depth, g)
    for i in range(0, n, 37):
        np.testing.assert_array_equal(batch[i], extract_crops(depth, g[i])[0])
