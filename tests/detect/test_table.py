"""The supporting table (rtg.detect.table): a table over a larger floor, hovering fingers, a workspace."""

from __future__ import annotations

import numpy as np
import pytest

from rtg.colors import PALETTE
from rtg.detect import DiscoveryConfig, GrabCutDiscovery
from rtg.errors import DetectionError
from rtg.testing.synthetic_scenes import Box, Cylinder, SyntheticScene, best_iou, gt_masks, render_scene

SHAPES = (
    Box((-0.08, -0.06), (0.05, 0.04, 0.06), 0.3, PALETTE["red"]),
    Cylinder((0.06, 0.05), 0.03, 0.09, PALETTE["blue"]),
    Box((0.05, -0.08), (0.06, 0.05, 0.03), -0.4, PALETTE["yellow"]),
)


def _oblique_frame(half_x: float = 0.25, half_y: float = 0.3, floor_m: float = 0.72):
    """An oblique view (about 50 degrees from the normal) of a table top of 2 half_x x 2 half_y metres; beyond
    its edge the rays hit a floor ``floor_m`` below it, which fills most of the image."""
    scene = SyntheticScene(shapes=SHAPES, width=320, height=240, f=260.0, eye=(0.75, 0.0, 0.65))
    fr = render_scene(scene)
    R, o = fr.T_world_cam[:3, :3], fr.T_world_cam[:3, 3]
    h, w = fr.depth.shape
    u, v = np.meshgrid(np.arange(w), np.arange(h))
    rays_c = np.stack([(u - fr.K[0, 2]) / fr.K[0, 0], (v - fr.K[1, 2]) / fr.K[1, 1], np.ones((h, w))], axis=-1)
    rays_w = rays_c @ R.T
    with np.errstate(divide="ignore", invalid="ignore"):
        t_table = -o[2] / rays_w[..., 2]
        hit = o + t_table[..., None] * rays_w
        off_table = (fr.seg < 0) & ~((np.abs(hit[..., 0]) <= half_x) & (np.abs(hit[..., 1]) <= half_y) & (t_table > 0))
        t_floor = (-floor_m - o[2]) / rays_w[..., 2]
    depth = fr.depth.copy()
    depth[off_table] = np.where(t_floor[off_table] > 0, t_floor[off_table], np.inf)  # z of rays_c is 1
    rgb = fr.rgb.copy()
    rgb[off_table] = (60, 70, 90)
    return fr, depth.astype(np.float32), rgb


def test_the_table_not_the_larger_floor():
    fr, depth, rgb = _oblique_frame()
    table_px = int(((fr.seg < 0) & (depth < fr.depth + 1e-6)).sum())
    assert table_px < 0.5 * depth.size  # the floor is the larger plane
    r = GrabCutDiscovery().run(rgb, depth, fr.K, rng=0)
    assert r.table is not None and r.reason is None
    cam_height = fr.T_world_cam[2, 3]
    assert r.plane.offset == pytest.approx(cam_height, abs=2e-3)
    assert len(r.detections) == 3
    for g in gt_masks(fr, 3):
        assert best_iou(g, r.detections) >= 0.85
    assert not (r.table.extent & (depth > fr.depth + 0.1)).mean() > 0.02  # the extent stays off the floor


def test_hovering_fingers_and_border_clutter_are_not_objects():
    fr, depth, rgb = _oblique_frame()
    d = depth.copy()
    h, w = d.shape
    d[h - 40 :, 40:60] = 0.25  # a finger entering from the bottom border, far above the table
    d[h - 40 :, 90:110] = 0.25
    d[150:175, 250:270] -= 0.12  # a small thing hanging above the table near its edge
    r = GrabCutDiscovery().run(rgb, d, fr.K, rng=0)
    assert len(r.detections) == 3, r.detections
    assert r.rejected >= 1
    for g in gt_masks(fr, 3):
        assert best_iou(g, r.detections) >= 0.85


def test_workspace_polygon_keeps_the_objects_inside():
    fr, depth, rgb = _oblique_frame()
    full = GrabCutDiscovery().discover(rgb, depth, fr.K, rng=0)
    u0 = min(d.centroid_px[0] for d in full)
    poly = ((0.0, 0.0), (u0 + 5.0, 0.0), (u0 + 5.0, 239.0), (0.0, 239.0))
    some = GrabCutDiscovery(DiscoveryConfig(workspace_px=poly)).discover(rgb, depth, fr.K, rng=0)
    assert len(some) == 1 and some[0].centroid_px[0] == pytest.approx(u0, abs=2.0)
    box = GrabCutDiscovery(DiscoveryConfig(workspace_box_m=(-5.0, -5.0, 5.0, 5.0))).discover(rgb, depth, fr.K, rng=0)
    assert len(box) == 3
    none = GrabCutDiscovery(DiscoveryConfig(workspace_box_m=(4.0, 4.0, 5.0, 5.0))).run(rgb, depth, fr.K, rng=0)
    assert none.detections == [] and none.reason.startswith("no object on the table")


def test_no_table_is_a_reason_and_a_detection_error():
    rng = np.random.default_rng(0)
    depth = rng.uniform(0.3, 3.0, size=(120, 160)).astype(np.float32)
    K = np.array([[150.0, 0, 80], [0, 150.0, 60], [0, 0, 1]])
    r = GrabCutDiscovery().run(None, depth, K, rng=0)
    assert r.table is None and r.detections == [] and r.reason.startswith("no table found")
    with pytest.raises(DetectionError, match="no table found"):
        GrabCutDiscovery().discover(None, depth, K, rng=0)


def _with_arm(fr, depth, x=-0.02, half_width=0.02, z_range=(0.04, 0.6)):
    """Add a vertical slab (an arm reaching down from above) at world x over the table, y in ±half_width."""
    R, o = fr.T_world_cam[:3, :3], fr.T_world_cam[:3, 3]
    h, w = depth.shape
    u, v = np.meshgrid(np.arange(w), np.arange(h))
    rays_w = np.stack([(u - fr.K[0, 2]) / fr.K[0, 0], (v - fr.K[1, 2]) / fr.K[1, 1], np.ones((h, w))], axis=-1) @ R.T
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (x - o[0]) / rays_w[..., 0]
    p = o + t[..., None] * rays_w
    arm = (t > 0) & (np.abs(p[..., 1]) < half_width) & (p[..., 2] > z_range[0]) & (p[..., 2] < z_range[1])
    arm &= t < depth  # t is the depth: the z of rays in the camera frame is 1
    out = depth.copy()
    out[arm] = t[arm]
    return out, arm


@pytest.mark.parametrize("hover_fraction", [0.3, 1.0])
def test_an_arm_reaching_down_is_not_an_object(hover_fraction):
    fr, depth, rgb = _oblique_frame()
    d, arm = _with_arm(fr, depth)
    assert arm.sum() > 300
    cfg = DiscoveryConfig(hover_fraction=hover_fraction)  # 1.0: the height limit alone must drop it
    r = GrabCutDiscovery(cfg).run(rgb, d, fr.K, rng=0)
    for det in r.detections:
        assert (det.mask & arm).sum() < 0.2 * det.mask.sum(), det
    assert r.rejected >= 1


@pytest.mark.parametrize("finger_depth", [0.12, 0.45])
def test_top_down_view_with_gripper_fingers_at_the_bottom_edge(finger_depth):
    """A camera looking straight down (a wrist camera), the gripper's two fingers entering from the bottom edge
    in front of the lens (0.45 m: 15 cm above the table, inside the objects' height range): the objects are
    found, the fingers are not."""
    scene = SyntheticScene(shapes=SHAPES, width=320, height=240, f=260.0, eye=(0.0, 0.0, 0.6))
    fr = render_scene(scene)
    d = fr.depth.copy()
    h, w = d.shape
    d[h - 50 :, 70:95] = finger_depth
    d[h - 50 :, 225:250] = finger_depth
    r = GrabCutDiscovery().run(fr.rgb, d, fr.K, rng=0)
    assert r.plane.offset == pytest.approx(0.6, abs=2e-3)
    assert len(r.detections) == 3, r.detections
    for g in gt_masks(fr, 3):
        assert best_iou(g, r.detections) >= 0.85
