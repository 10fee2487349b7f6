"""GrabCutDiscovery on analytic scenes whose masks, sizes and plane are known exactly."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rtg.colors import PALETTE
from rtg.detect import DiscoveryConfig, GrabCutDiscovery
from rtg.errors import ConfigError, DetectionError, InputError
from rtg.testing.synthetic_scenes import SEPARATE, Box, Cylinder, SyntheticScene, best_iou, gt_masks, render_scene


@pytest.fixture(scope="module")
def refined(separate_scene):
    _, fr = separate_scene
    return GrabCutDiscovery().run(fr.rgb, fr.depth, fr.K, rng=0)


def test_finds_each_object_with_high_iou_and_right_colour(separate_scene, refined):
    _, fr = separate_scene
    dets = refined.detections
    assert len(dets) == 3
    for i, g in enumerate(gt_masks(fr, 3)):
        assert best_iou(g, dets) >= 0.95, i
    colours = {d.color for d in dets}
    assert colours == {"red", "blue", "green"}
    # sorted left to right, labels are positions
    us = [d.centroid_px[0] for d in dets]
    assert us == sorted(us) and [d.label for d in dets] == [0, 1, 2]


def test_plane_matches_the_rendered_table(separate_scene, refined):
    scene, fr = separate_scene
    R = fr.T_world_cam[:3, :3]
    np.testing.assert_allclose(refined.plane.normal, R.T @ np.array([0.0, 0.0, 1.0]), atol=1e-4)
    assert refined.plane.offset == pytest.approx(scene.eye[2], abs=1e-4)  # camera height above the table


def test_metric_size_height_and_centroid(separate_scene, refined):
    _, fr = separate_scene
    R, t = fr.T_world_cam[:3, :3], fr.T_world_cam[:3, 3]
    for shape, d in zip(SEPARATE, _by_gt(fr, refined.detections, 3)):
        if isinstance(shape, Box):
            extent, height = sorted(shape.size[:2], reverse=True), shape.size[2]
        else:
            extent, height = [2 * shape.radius] * 2, shape.height
        assert d.height_m == pytest.approx(height, abs=0.003)
        np.testing.assert_allclose(d.size_m[:2], extent, atol=0.006)
        assert d.size_m[2] == pytest.approx(height, abs=0.003)
        # the 3-D centroid lies on the visible surface, within the object's footprint and height
        world = R @ d.centroid_cam + t
        assert np.linalg.norm(world[:2] - np.asarray(shape.center_xy)) < max(extent) / 2 + 1e-3
        assert 0.0 < world[2] <= height + 1e-3
        x0, y0, x1, y1 = d.bbox
        vs, us = np.nonzero(d.mask)
        assert (x0, y0, x1, y1) == (us.min(), vs.min(), us.max() + 1, vs.max() + 1)
        assert d.area_px == int(d.mask.sum())
        assert 0.0 < d.score <= 1.0


def _by_gt(fr, dets, n):
    out = []
    for g in gt_masks(fr, n):
        out.append(max(dets, key=lambda d: np.logical_and(g, d.mask).sum()))
    return out


def test_grabcut_beats_depth_seed_alone(separate_scene, refined):
    _, fr = separate_scene
    seed = GrabCutDiscovery(DiscoveryConfig(refine=False)).discover(fr.rgb, fr.depth, fr.K, rng=0)
    gts = gt_masks(fr, 3)
    iou_seed = np.mean([best_iou(g, seed) for g in gts])
    iou_gc = np.mean([best_iou(g, refined.detections) for g in gts])
    assert iou_seed > 0.85  # the seed is already a reasonable mask ...
    assert iou_gc > iou_seed + 0.01  # ... and GrabCut recovers the low band the height threshold cut off


def test_same_seed_same_masks(separate_scene):
    _, fr = separate_scene
    det = GrabCutDiscovery()
    a = det.discover(fr.rgb, fr.depth, fr.K, rng=np.random.default_rng(5))
    b = det.discover(fr.rgb, fr.depth, fr.K, rng=np.random.default_rng(5))
    assert len(a) == len(b)
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x.mask, y.mask)
        assert x.score == y.score


def test_depth_only_path(separate_scene):
    _, fr = separate_scene
    dets = GrabCutDiscovery().discover(None, fr.depth, fr.K, rng=0)
    assert len(dets) == 3
    assert all(d.color is None and d.mean_rgb is None for d in dets)
    for g in gt_masks(fr, 3):
        assert best_iou(g, dets) >= 0.9


def test_touching_objects_of_different_colour_come_out_separate(touching_scene):
    _, fr = touching_scene
    dets = GrabCutDiscovery().discover(fr.rgb, fr.depth, fr.K, rng=0)
    assert len(dets) == 2
    assert {d.color for d in dets} == {"yellow", "purple"}
    for g in gt_masks(fr, 2):
        assert best_iou(g, dets) >= 0.9
    # no pixel is claimed twice
    assert not np.logical_and(dets[0].mask, dets[1].mask).any()
    # without colour there is no cue to split them: one region covering both
    merged = GrabCutDiscovery().discover(None, fr.depth, fr.K, rng=0)
    assert len(merged) == 1
    assert best_iou(fr.seg >= 0, merged) >= 0.9


def test_touching_objects_of_one_colour_split_by_depth_step():
    shapes = (
        Box((-0.02, 0.0), (0.04, 0.05, 0.03), 0.0, PALETTE["red"]),
        Box((0.02, 0.0), (0.04, 0.05, 0.08), 0.0, PALETTE["red"]),
    )
    fr = render_scene(SyntheticScene(shapes=shapes))
    for rgb in (fr.rgb, None):
        dets = GrabCutDiscovery().discover(rgb, fr.depth, fr.K, rng=0)
        assert len(dets) == 2
        for g in gt_masks(fr, 2):
            assert best_iou(g, dets) >= 0.85


def test_empty_table_gives_empty_list():
    fr = render_scene(SyntheticScene(shapes=()), noise_std=0.001, rng=np.random.default_rng(0))
    assert GrabCutDiscovery().discover(fr.rgb, fr.depth, fr.K, rng=0) == []
    assert GrabCutDiscovery().discover(None, fr.depth, fr.K, rng=0) == []


def test_holes_do_not_break_plane_or_grabcut(separate_scene):
    _, fr = separate_scene
    rng = np.random.default_rng(1)
    depth = fr.depth.copy()
    holes = rng.random(depth.shape) < 0.05
    depth[holes & (rng.random(depth.shape) < 0.5)] = np.nan
    depth[holes & ~np.isnan(depth)] = 0.0
    vs, us = np.nonzero(fr.seg == 0)
    depth[vs.min() + 3 : vs.min() + 9, us.min() : us.max() + 1] = np.nan  # a band across the red box
    depth[:, :20] = np.inf
    for rgb in (fr.rgb, None):
        dets = GrabCutDiscovery().discover(rgb, depth, fr.K, rng=0)
        assert len(dets) == 3
        for g in gt_masks(fr, 3):
            assert best_iou(g, dets) >= 0.85


def test_depth_noise(separate_scene):
    scene, _ = separate_scene
    fr = render_scene(scene, noise_std=0.0015, rng=np.random.default_rng(3))
    dets = GrabCutDiscovery().discover(fr.rgb, fr.depth, fr.K, rng=0)
    assert len(dets) == 3
    for g in gt_masks(fr, 3):
        assert best_iou(g, dets) >= 0.9


def test_bad_inputs(separate_scene):
    _, fr = separate_scene
    det = GrabCutDiscovery()
    with pytest.raises(InputError, match="depth"):
        det.discover(fr.rgb, np.stack([fr.depth, fr.depth], axis=-1), fr.K)
    with pytest.raises(InputError, match="depth"):
        det.discover(fr.rgb, (fr.depth * 1000).astype(np.uint16), fr.K)
    with pytest.raises(InputError, match="rgb"):
        det.discover(fr.rgb[:-1], fr.depth, fr.K)
    with pytest.raises(InputError, match="K"):
        det.discover(fr.rgb, fr.depth, fr.K[:2])
    with pytest.raises(DetectionError, match="valid depth"):
        det.discover(fr.rgb, np.full_like(fr.depth, np.nan), fr.K)
    with pytest.raises(ConfigError, match="rng"):
        det.discover(fr.rgb, fr.depth, fr.K, rng="seed")


@pytest.mark.parametrize(
    ("field", "value"),
    [("min_height_m", 0.0), ("max_height_m", 0.001), ("grabcut_iterations", 0), ("refine", 1), ("margin_frac", 2.0)],
)
def test_config_validation_names_the_field(field, value):
    with pytest.raises(ConfigError, match=field):
        DiscoveryConfig(**{field: value})


_COLOURS = list(PALETTE)


@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    st.lists(
        st.tuples(
            st.floats(0.025, 0.06),  # footprint side / diameter
            st.floats(0.02, 0.09),  # height
            st.floats(-0.8, 0.8),  # yaw
            st.booleans(),  # box or cylinder
        ),
        min_size=1,
        max_size=4,
    ),
    st.integers(0, 2**16),
)
def test_property_random_separated_objects(specs, seed):
    """Any set of separated boxes / cylinders of distinct colours: each is found with IoU >= 0.9."""
    slots = [(-0.08, -0.08), (-0.08, 0.08), (0.06, -0.08), (0.06, 0.08)]
    shapes = []
    for (side, height, yaw, is_box), (x, y), colour in zip(specs, slots, _COLOURS[seed % 8 :] + _COLOURS):
        rgb = PALETTE[colour]
        if is_box:
            shapes.append(Box((x, y), (side, 0.8 * side, height), yaw, rgb))
        else:
            shapes.append(Cylinder((x, y), side / 2, height, rgb))
    fr = render_scene(SyntheticScene(shapes=tuple(shapes)))
    dets = GrabCutDiscovery().discover(fr.rgb, fr.depth, fr.K, rng=seed)
    assert len(dets) == len(shapes)
    for i, g in enumerate(gt_masks(fr, len(shapes))):
        assert best_iou(g, dets) >= 0.9
        d = max(dets, key=lambda d: np.logical_and(g, d.mask).sum())
        assert d.height_m == pytest.approx(specs[i][1], abs=0.004)


def test_downsampled_grabcut_keeps_iou():
    """A 640x480 frame refined on ROIs shrunk to at most 48 px keeps IoU >= 0.95 against the exact masks."""
    fr = render_scene(SyntheticScene(shapes=SEPARATE, width=640, height=480, f=525.0))
    full = GrabCutDiscovery().discover(fr.rgb, fr.depth, fr.K, rng=0)
    small = GrabCutDiscovery(DiscoveryConfig(grabcut_max_side=48)).discover(fr.rgb, fr.depth, fr.K, rng=0)
    for g in gt_masks(fr, 3):
        assert best_iou(g, full) >= 0.98
        assert best_iou(g, small) >= 0.95


def test_noise_raises_the_height_threshold(separate_scene):
    scene, _ = separate_scene
    fr = render_scene(scene, noise_std=0.002, rng=np.random.default_rng(4))
    r = GrabCutDiscovery().run(fr.rgb, fr.depth, fr.K, rng=0)
    assert r.plane.rms_m == pytest.approx(0.002, rel=0.35)  # inliers within 5 mm: slightly under sigma
    assert len(r.detections) == 3  # table noise (up to ~4 sigma) does not become objects
    for g in gt_masks(fr, 3):
        assert best_iou(g, r.detections) >= 0.9


def test_three_touching_colours_split():
    shapes = (
        Box((-0.04, 0.0), (0.04, 0.05, 0.05), 0.0, PALETTE["red"]),
        Box((0.0, 0.0), (0.04, 0.05, 0.05), 0.0, PALETTE["green"]),
        Box((0.04, 0.0), (0.04, 0.05, 0.05), 0.0, PALETTE["blue"]),
    )
    fr = render_scene(SyntheticScene(shapes=shapes))
    dets = GrabCutDiscovery().discover(fr.rgb, fr.depth, fr.K, rng=0)
    assert sorted(d.color for d in dets) == ["blue", "green", "red"]
    for g in gt_masks(fr, 3):
        assert best_iou(g, dets) >= 0.9
