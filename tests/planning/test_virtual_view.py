"""The virtual top-down view: an oblique camera's depth re-projected straight down the table's normal, checked
against depth computed in closed form (ray–plane intersections), and the planner's use of it."""

from __future__ import annotations

import numpy as np
import pytest

from rtg.errors import InputError
from rtg.grasp.types import DEPTH_OFFSET_RANGE
from rtg.planning.virtual_view import top_down_view, view_tilt_deg


def _look_at(eye: np.ndarray, target: np.ndarray) -> np.ndarray:
    """(4, 4) camera-to-world transform of an OpenCV camera at ``eye`` looking at ``target`` (world z up)."""
    z = target - eye
    z /= np.linalg.norm(z)
    x = np.cross(z, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    T = np.eye(4)
    T[:3, :3] = np.column_stack([x, y, z])
    T[:3, 3] = eye
    return T


def _render(T_wc: np.ndarray, K: np.ndarray, shape: tuple[int, int], box: tuple[np.ndarray, np.ndarray, float]):
    """Exact depth of the world plane z = 0 with a box top (x/y range, height h) in a pinhole camera.

    The box is drawn as its top face only (a raised rectangle), which is what a camera above it sees; its side
    faces are not needed for the test, which looks at the top and at the table away from the box.
    """
    H, W = shape
    v, u = np.mgrid[0:H, 0:W].astype(np.float64)
    rays = np.stack([(u - K[0, 2]) / K[0, 0], (v - K[1, 2]) / K[1, 1], np.ones_like(u)], axis=-1)  # z = 1
    Rw = rays @ T_wc[:3, :3].T
    o = T_wc[:3, 3]
    (lo, hi, h) = box
    depth = np.full(shape, np.nan)
    for height, inside_box in ((h, True), (0.0, False)):
        t = (height - o[2]) / Rw[..., 2]  # camera depth: the ray has unit z in the camera frame
        p = o + t[..., None] * Rw
        inb = (p[..., 0] >= lo[0]) & (p[..., 0] <= hi[0]) & (p[..., 1] >= lo[1]) & (p[..., 1] <= hi[1])
        hit = (t > 0) & (inb if inside_box else ~inb) & np.isnan(depth)
        depth[hit] = t[hit]
    return depth


def test_top_down_view_matches_closed_form_depth() -> None:
    K = np.array([[600.0, 0, 319.5], [0, 600.0, 239.5], [0, 0, 1]])
    target = np.array([0.0, 0.0, 0.0])
    eye = np.array([-0.55, 0.1, 0.55])  # about 45° from the table normal, 0.78 m away
    T_wc = _look_at(eye, target)
    box = (np.array([-0.04, -0.03]), np.array([0.04, 0.03]), 0.05)
    depth = _render(T_wc, K, (480, 640), box).astype(np.float32)
    R = T_wc[:3, :3]
    n_cam = R.T @ np.array([0.0, 0.0, 1.0])
    offset = float(eye[2])  # n · p + d = 0 on the table; the camera is eye[2] above it
    assert view_tilt_deg(n_cam) == pytest.approx(np.degrees(np.arccos(eye[2] / np.linalg.norm(eye))), abs=1e-6)
    center_cam = R.T @ (np.array([0.0, 0.0, 0.05]) - eye)
    vv = top_down_view(depth, K, n_cam, offset, center_cam, distance=0.70, focal=525.0)
    assert vv.depth.shape == (480, 640)
    Tv = vv.T_camera_view
    # the virtual camera looks straight down, 0.70 m above the table, over the box's centre
    np.testing.assert_allclose(Tv[:3, 2], -n_cam, atol=1e-12)
    np.testing.assert_allclose(n_cam @ Tv[:3, 3] + offset, 0.70, atol=1e-12)
    # depth along the virtual axis: 0.70 on the table, 0.65 on the box top (up to the gap-filling mean)
    ok = np.isfinite(vv.depth)
    assert ok.mean() > 0.5
    vals = vv.depth[ok]
    on_table = np.abs(vals - 0.70) < 2e-3
    on_box = np.abs(vals - 0.65) < 2e-3
    assert (on_table | on_box).mean() > 0.98
    # the box top lands where the virtual camera sees it: an 8 x 6 cm rectangle (64.6 x 48.5 px at 0.65 m, turned
    # by the camera's azimuth) centred on the principal point
    rows, cols = np.nonzero(np.abs(vv.depth - 0.65) < 2e-3)
    assert abs(cols.mean() - 319.5) < 3 and abs(rows.mean() - 239.5) < 3
    assert len(rows) == pytest.approx((0.08 * 525 / 0.65) * (0.06 * 525 / 0.65), rel=0.1)
    # masks follow: the real pixels of the box top map onto the virtual box top
    top = np.isfinite(depth) & _top_pixels(T_wc, K, depth, 0.05)
    assert top.sum() > 500
    vm = vv.mask(top, close_px=0)
    assert vm.sum() > 100 and np.all(np.abs(vv.depth[vm] - 0.65) < 2e-3)


def _top_pixels(T_wc: np.ndarray, K: np.ndarray, depth: np.ndarray, h: float) -> np.ndarray:
    """Real pixels whose point lies at height h (the box top)."""
    H, W = depth.shape
    v, u = np.mgrid[0:H, 0:W].astype(np.float64)
    p = np.stack([(u - K[0, 2]) * depth / K[0, 0], (v - K[1, 2]) * depth / K[1, 1], depth], axis=-1)
    pw = p @ T_wc[:3, :3].T + T_wc[:3, 3]
    return np.abs(pw[..., 2] - h) < 1e-6


def test_top_down_view_bad_input() -> None:
    K = np.array([[600.0, 0, 319.5], [0, 600.0, 239.5], [0, 0, 1]])
    depth = np.ones((480, 640), np.float32)
    with pytest.raises(InputError, match="unit normal"):
        top_down_view(depth, K, np.array([0.0, 0.0, -2.0]), 1.0, np.zeros(3))
    with pytest.raises(InputError, match="distance"):
        top_down_view(depth, K, np.array([0.0, 0.0, -1.0]), 1.0, np.zeros(3), distance=0.0)
    with pytest.raises(InputError, match="expected depth"):
        top_down_view(depth[0], K, np.array([0.0, 0.0, -1.0]), 1.0, np.zeros(3))


def test_planner_plans_oblique_views_top_down() -> None:
    """A simulated camera 45° from the table normal: the planner switches to the top-down view, the grasp lies
    on the target and approaches down the table's normal; at the default 18° it plans in the camera's image."""
    from rtg.detect import Query
    from rtg.planning import Planner, PlannerConfig
    from rtg.sim import CameraConfig, SimConfig, World

    planner = Planner(PlannerConfig(budget=20))
    for tilt, view in ((45.0, "top_down"), (18.0, "camera")):
        cfg = SimConfig(num_objects=1, object_split="primitives", objects=("primitives/cuboid",),
                        camera=CameraConfig(tilt_deg=tilt))
        with World(cfg) as w:
            obs = w.reset(seed=3)
        # by colour: at 45° the robot's base is in view beyond the table
        res = planner.plan(obs.depth, obs.K, obs.rgb, query=Query(color=obs.objects[0].color), rng=0)
        assert res.ok, res.reason
        assert res.view == view
        n_cam = obs.T_world_cam[:3, :3].T @ np.array([0.0, 0.0, 1.0])
        assert res.camera_tilt_deg == pytest.approx(tilt, abs=2.0)
        approach = np.asarray(res.pose_camera.rotation)[:, 2]
        if view == "top_down":
            assert np.degrees(np.arccos(np.clip(approach @ -n_cam, -1, 1))) < 1.0
        else:
            np.testing.assert_allclose(approach, [0.0, 0.0, 1.0], atol=1e-9)
        # the grasp centre lies on the object: within 2 mm across the approach axis of a visible point, and
        # no deeper along it than the searched gripper depth below the surface (+ 1 cm for the surface's relief)
        v, u = np.nonzero(obs.seg == obs.objects[0].id)
        z = obs.depth[v, u].astype(np.float64)
        pts = np.column_stack([(u - obs.K[0, 2]) * z / obs.K[0, 0], (v - obs.K[1, 2]) * z / obs.K[1, 1], z])
        rel = pts - np.asarray(res.pose_camera.position)
        along = rel @ approach
        lateral = np.linalg.norm(rel - np.outer(along, approach), axis=1)
        near = lateral < 0.002
        assert near.any(), float(lateral.min())
        assert np.min(np.abs(along[near])) < DEPTH_OFFSET_RANGE[1] + 0.01
        assert res.to_dict()["view"]["name"] == view


def _splat_reference(uu: np.ndarray, vv: np.ndarray, z: np.ndarray, radius: np.ndarray, shape: tuple[int, int]
                     ) -> np.ndarray:
    """Nearest-point-wins splatting, point by point: each point covers the (2r + 1)² square around its pixel."""
    h, w = shape
    out = np.full((h, w), np.inf)
    for u, v, zi, r in zip(uu, vv, z, radius):
        v0, v1, u0, u1 = max(v - r, 0), min(v + r + 1, h), max(u - r, 0), min(u + r + 1, w)
        if v0 < v1 and u0 < u1:
            np.minimum(out[v0:v1, u0:u1], zi, out=out[v0:v1, u0:u1])
    return out


def test_top_down_view_splats_like_point_by_point_reference() -> None:
    """The view's z-buffer (points grouped by splat radius, each group spread by a minimum filter, on an image
    padded so that points just outside reach the border) equals splatting each point over its own square."""
    K = np.array([[300.0, 0, 79.5], [0, 300.0, 59.5], [0, 0, 1]])
    T_wc = _look_at(np.array([-0.5, 0.05, 0.45]), np.array([0.0, 0.0, 0.0]))  # oblique: radii 0–3 occur
    box = (np.array([-0.04, -0.03]), np.array([0.04, 0.03]), 0.05)
    depth = _render(T_wc, K, (120, 160), box)
    depth[::7, ::5] = np.nan  # holes
    R = T_wc[:3, :3]
    n_cam = R.T @ np.array([0.0, 0.0, 1.0])
    center = R.T @ (np.array([0.0, 0.0, 0.0]) - T_wc[:3, 3])
    shape = (60, 80)
    vv = top_down_view(depth, K, n_cam, float(T_wc[2, 3]), center, distance=0.5, focal=200.0, shape=shape,
                       fill_iterations=0)
    # the same projection, done here from the returned pose, then splatted point by point
    ok = np.isfinite(depth)
    v, u = np.nonzero(ok)
    z = depth[v, u]
    pts = np.column_stack([(u - K[0, 2]) * z / K[0, 0], (v - K[1, 2]) * z / K[1, 1], z])
    Tv = vv.T_camera_view
    pv = (pts - Tv[:3, 3]) @ Tv[:3, :3]
    uu = np.rint(vv.K[0, 0] * pv[:, 0] / pv[:, 2] + vv.K[0, 2]).astype(int)
    vr = np.rint(vv.K[1, 1] * pv[:, 1] / pv[:, 2] + vv.K[1, 2]).astype(int)
    cos = np.maximum(np.abs((pts / np.linalg.norm(pts, axis=1, keepdims=True)) @ n_cam), 0.2)
    radius = np.clip(np.ceil(((z / K[0, 0]) / cos * vv.K[0, 0] / pv[:, 2] - 1.0) / 2.0), 0, 3).astype(int)
    assert set(np.unique(radius)) >= {0, 1}
    ref = _splat_reference(uu, vr, pv[:, 2], radius, shape)
    got = np.where(np.isfinite(vv.depth), vv.depth, np.inf)
    np.testing.assert_allclose(got, ref.astype(np.float32), rtol=1e-6)
    assert np.isfinite(ref).mean() > 0.5
