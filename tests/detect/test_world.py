"""Discovery on PyBullet scenes from rtg.sim.World, with the renderer's segmentation as ground truth."""

from __future__ import annotations

import numpy as np
import pytest

from rtg.detect import GrabCutDiscovery, Query, masks_from_labels, match_masks, select

pytest.importorskip("pybullet")


@pytest.fixture(scope="module")
def scene():
    from rtg.sim import SimConfig, World

    world = World(SimConfig(num_objects=4, object_split="primitives"))
    try:
        obs = world.reset(seed=0)
    finally:
        world.close()
    return obs


def test_every_visible_object_found_with_its_colour(scene):
    obs = scene
    ids, gts = masks_from_labels(obs.seg, min_px=100)
    assert len(ids) >= 3
    result = GrabCutDiscovery().run(obs.rgb, obs.depth, obs.K, rng=0)
    dets = result.detections
    m = match_masks([d.mask for d in dets], gts)
    assert len(dets) == len(gts)  # no false positives (robot, table edge, floor)
    assert m.gt_iou(len(gts)).min() >= 0.9
    for di, gi in m.pairs:
        info = obs.objects[ids[gi]]
        assert dets[di].color == info.color
        # height above the table and 3-D centroid against the simulator's AABB
        top = info.aabb_max[2] - obs.table_height
        assert dets[di].height_m == pytest.approx(top, abs=0.006)
        world = obs.T_world_cam[:3, :3] @ dets[di].centroid_cam + obs.T_world_cam[:3, 3]
        lo, hi = np.asarray(info.aabb_min), np.asarray(info.aabb_max)
        assert np.all(world >= lo - 0.003) and np.all(world <= hi + 0.003)
    # the table plane: normal is world +z, offset is the camera's height above the table top
    n_world = obs.T_world_cam[:3, :3] @ result.plane.normal
    np.testing.assert_allclose(n_world, [0.0, 0.0, 1.0], atol=1e-3)
    assert result.plane.offset == pytest.approx(obs.T_world_cam[2, 3] - obs.table_height, abs=1e-3)


def test_colour_query_selects_the_right_object(scene):
    obs = scene
    dets = GrabCutDiscovery().discover(obs.rgb, obs.depth, obs.K, rng=0)
    for info in obs.objects:
        gt = obs.seg == info.id
        if gt.sum() < 100:
            continue
        chosen = select(dets, Query(color=info.color))
        iou = np.logical_and(chosen.mask, gt).sum() / np.logical_or(chosen.mask, gt).sum()
        assert iou >= 0.9


def test_depth_only_on_world_scene(scene):
    obs = scene
    ids, gts = masks_from_labels(obs.seg, min_px=100)
    dets = GrabCutDiscovery().discover(None, obs.depth, obs.K, rng=0)
    m = match_masks([d.mask for d in dets], gts)
    assert len(dets) == len(gts)
    assert m.gt_iou(len(gts)).mean() >= 0.9
