"""Tests for rtg.grasp.antipodal on synthetic box depth images."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rtg.errors import ConfigError, InputError
from rtg.grasp.antipodal import AntipodalConfig, depth_edges, sample_antipodal
from rtg.grasp.types import FINGER_TIP_Z, wrap_angle

K = np.array([[525.0, 0.0, 319.5], [0.0, 525.0, 239.5], [0.0, 0.0, 1.0]])
H, W = 480, 640
TABLE, TOP = 0.70, 0.65


def _scene(boxes: list[tuple[int, int, int, int]]) -> np.ndarray:
    depth = np.full((H, W), TABLE, np.float32)
    for r0, r1, c0, c1 in boxes:
        depth[r0:r1, c0:c1] = TOP
    return depth


def _box_mask(r0: int, r1: int, c0: int, c1: int) -> np.ndarray:
    m = np.zeros((H, W), bool)
    m[r0:r1, c0:c1] = True
    return m


BOX = (200, 240, 300, 360)  # 40 x 60 px = 4.95 x 7.4 cm at 0.65 m


def test_grasps_are_across_the_box() -> None:
    depth = _scene([BOX])
    cfg = AntipodalConfig()
    g = sample_antipodal(depth, K, np.random.default_rng(0), 60, mask=_box_mask(*BOX), config=cfg)
    assert 30 <= len(g) <= 60
    r0, r1, c0, c1 = BOX
    u, v, z, th = g.T
    # Centres inside the box.
    assert np.all((u >= c0 - 0.5) & (u <= c1 - 0.5) & (v >= r0 - 0.5) & (v <= r1 - 0.5))
    # Jaw axis within the friction cone of one of the face normals (0 or 90 degrees).
    alpha = math.atan(cfg.friction_coef)
    off_axis = np.minimum(np.abs(wrap_angle(th)), np.abs(np.abs(wrap_angle(th)) - np.pi / 2))
    assert np.all(off_axis <= alpha + 0.05)
    # Independent geometric check: the jaw line through the centre leaves the box within the max width.
    for ui, vi, thi in zip(u, v, th):
        ts = np.linspace(-80, 80, 3201)
        uu, vv = ui + ts * np.cos(thi), vi + ts * np.sin(thi)
        on = (uu >= c0 - 0.5) & (uu <= c1 - 0.5) & (vv >= r0 - 0.5) & (vv <= r1 - 0.5)
        chord_m = (ts[on].max() - ts[on].min()) * TOP / K[0, 0]
        assert chord_m <= cfg.max_width + 2.5 * TOP / K[0, 0]
    # Gripper depth 0.5 – 5 cm below the box top.
    assert np.all((z >= TOP + cfg.depth_offset_min - 1e-6) & (z <= TOP + cfg.depth_offset_max + 1e-6))
    assert np.all((th >= -np.pi / 2) & (th < np.pi / 2))
    # Both directions are found: across the short and across the long side.
    assert np.any(off_axis == np.abs(wrap_angle(th))) and np.any(np.abs(np.abs(th) - np.pi / 2) < alpha)


def test_deterministic_under_a_seed() -> None:
    depth = _scene([BOX])
    a = sample_antipodal(depth, K, np.random.default_rng(5), 40)
    b = sample_antipodal(depth, K, np.random.default_rng(5), 40)
    c = sample_antipodal(depth, K, np.random.default_rng(6), 40)
    np.testing.assert_array_equal(a, b)
    assert a.shape != c.shape or not np.array_equal(a, c)


def test_mask_restricts_grasps_to_its_object() -> None:
    other = (300, 330, 100, 140)
    depth = _scene([BOX, other])
    mask = _box_mask(*other)
    g = sample_antipodal(depth, K, np.random.default_rng(1), 30, mask=mask)
    assert len(g) > 0
    assert np.all(mask[np.rint(g[:, 1]).astype(int), np.rint(g[:, 0]).astype(int)])
    free = sample_antipodal(depth, K, np.random.default_rng(1), 60)
    on_box = _box_mask(*BOX)[np.rint(free[:, 1]).astype(int), np.rint(free[:, 0]).astype(int)]
    on_other = mask[np.rint(free[:, 1]).astype(int), np.rint(free[:, 0]).astype(int)]
    assert on_box.any() and on_other.any() and np.all(on_box | on_other)


def test_too_wide_box_and_flat_scene_give_no_grasps() -> None:
    wide = (150, 260, 250, 360)  # 110 px = 13.6 cm both ways
    g = sample_antipodal(_scene([wide]), K, np.random.default_rng(0), 20)
    assert g.shape == (0, 4)
    # A tilted plane whose slope (1 mm/px) is below the edge threshold has no edges at all.
    vv = np.mgrid[0:H, 0:W][0]
    ramp = (0.6 + 0.001 * vv).astype(np.float32)
    assert not depth_edges(ramp, 0.0025)[2][2:-2].any()
    assert sample_antipodal(ramp, K, np.random.default_rng(0), 20).shape == (0, 4)


def test_narrower_max_width_excludes_long_side() -> None:
    depth = _scene([BOX])
    cfg = AntipodalConfig(max_width=0.06)  # 7.4 cm side no longer fits, 4.95 cm side does
    g = sample_antipodal(depth, K, np.random.default_rng(2), 40, config=cfg)
    assert len(g) > 0
    assert np.all(np.abs(np.abs(g[:, 3]) - np.pi / 2) <= math.atan(cfg.friction_coef) + 0.05)


def test_min_distance_between_grasps() -> None:
    depth = _scene([BOX])
    cfg = AntipodalConfig(min_grasp_dist_px=4.0, min_grasp_angle=math.radians(20))
    g = sample_antipodal(depth, K, np.random.default_rng(3), 100, config=cfg)
    for i in range(len(g)):
        for j in range(i):
            close = math.hypot(g[i, 0] - g[j, 0], g[i, 1] - g[j, 1]) < cfg.min_grasp_dist_px
            assert not (close and abs(wrap_angle(g[i, 3] - g[j, 3])) < cfg.min_grasp_angle)


def test_holes_do_not_create_grasps_or_errors() -> None:
    depth = _scene([BOX])
    depth[50:60, 50:60] = np.nan
    g = sample_antipodal(depth, K, np.random.default_rng(0), 20)
    assert len(g) > 0 and np.all(np.isfinite(g))
    assert not np.any((g[:, 0] < 70) & (g[:, 1] < 70))


@pytest.mark.parametrize(
    "kwargs",
    [{"friction_coef": -0.1}, {"max_width": 0.1}, {"depth_offset_max": 0.001}, {"seeds_per_grasp": 0},
     {"depth_grad_thresh": float("nan")}, {"finger_clearance": -0.001}, {"gripper_width": 0.2}],
)
def test_config_validation(kwargs: dict) -> None:
    with pytest.raises(ConfigError, match=next(iter(kwargs))):
        AntipodalConfig(**kwargs)


def test_bad_arguments() -> None:
    depth = _scene([BOX])
    with pytest.raises(InputError, match="mask"):
        sample_antipodal(depth, K, np.random.default_rng(0), 5, mask=np.ones((10, 10), bool))
    with pytest.raises(InputError, match="rng"):
        sample_antipodal(depth, K, 0, 5)  # type: ignore[arg-type]
    assert sample_antipodal(depth, K, np.random.default_rng(0), 0).shape == (0, 4)


def test_finger_clearance_keeps_fingertips_above_the_table() -> None:
    depth = _scene([BOX])
    g = sample_antipodal(depth, K, np.random.default_rng(8), 60)
    assert len(g) > 20
    cfg = AntipodalConfig()
    assert np.all(g[:, 2] + FINGER_TIP_Z + cfg.finger_clearance <= TABLE + 1e-6)
    # Without the check the Dex-Net range (up to 5 cm below the 5 cm tall box top) reaches the table.
    plain = sample_antipodal(depth, K, np.random.default_rng(8), 60, config=AntipodalConfig(finger_clearance=None))
    assert np.any(plain[:, 2] + FINGER_TIP_Z > TABLE)


def test_finger_clearance_drops_too_flat_objects_and_blocked_sides() -> None:
    flat = np.full((H, W), TABLE, np.float32)
    r0, r1, c0, c1 = BOX
    flat[r0:r1, c0:c1] = TABLE - 0.01  # 1 cm tall: no room for 0.5 cm depth + 0.74 cm tip + 0.2 cm clearance
    assert sample_antipodal(flat, K, np.random.default_rng(0), 20).shape == (0, 4)
    assert len(sample_antipodal(flat, K, np.random.default_rng(0), 20, config=AntipodalConfig(finger_clearance=None)))
    # A taller neighbour 1 cm to the right of the box blocks the finger sweeping in along u (θ ≈ 0),
    # so only grasps across the other pair of faces remain.
    depth = _scene([BOX])
    depth[r0 - 20 : r1 + 20, c1 + 8 : c1 + 30] = TOP - 0.05
    g = sample_antipodal(depth, K, np.random.default_rng(0), 40, mask=_box_mask(*BOX))
    assert len(g) > 0
    assert np.all(np.abs(np.abs(g[:, 3]) - np.pi / 2) <= math.atan(0.6) + 0.05)
