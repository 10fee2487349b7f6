"""World: camera geometry against ray casts, determinism, IK accuracy, gripper, bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rtg.errors import AssetError, ConfigError, RtgError
from rtg.sim import SimConfig, World
from rtg.sim.robot import quat_angle


def backproject(obs, mask: np.ndarray) -> np.ndarray:
    """World points (N, 3) of the pixels in ``mask`` using K and T_world_cam only."""
    v, u = np.nonzero(mask)
    z = obs.depth[v, u].astype(np.float64)
    K = obs.K
    x = (u - K[0, 2]) / K[0, 0] * z
    y = (v - K[1, 2]) / K[1, 1] * z
    pc = np.stack([x, y, z, np.ones_like(z)])
    return (obs.T_world_cam @ pc)[:3].T


@pytest.fixture(scope="module")
def empty_world():
    w = World(SimConfig(num_objects=0))
    yield w, w.reset(seed=0)
    w.close()


@pytest.fixture(scope="module")
def scene():
    w = World(SimConfig(num_objects=4, object_split="test"))
    yield w, w.reset(seed=3)
    w.close()


def test_observation_contract(scene):
    world, obs = scene
    H, W = obs.shape
    assert (H, W) == (480, 640)
    assert obs.rgb.shape == (H, W, 3) and obs.rgb.dtype == np.uint8
    assert obs.depth.shape == (H, W) and obs.depth.dtype == np.float32
    assert obs.seg.shape == (H, W) and obs.seg.dtype == np.int32
    assert obs.K.shape == (3, 3) and obs.T_world_cam.shape == (4, 4)
    assert [o.id for o in obs.objects] == list(range(4))
    assert set(np.unique(obs.seg)) <= {-1, 0, 1, 2, 3}
    # every object is visible and has a colour name of its own
    for o in obs.objects:
        assert (obs.seg == o.id).sum() > 50, o
    assert len({o.color for o in obs.objects}) == 4
    # camera distance to the table target inside Dex-Net's 0.65-0.75 m
    d = np.linalg.norm(obs.T_world_cam[:3, 3] - np.array(world.config.camera.target))
    assert 0.65 <= d <= 0.75


def test_table_pixels_backproject_onto_table_plane(empty_world):
    world, obs = empty_world
    pts = backproject(obs, obs.depth < world.config.camera.far * 0.99)
    on_table = (np.abs(pts[:, 0] - 0.6) < 0.38) & (np.abs(pts[:, 1]) < 0.48) & (pts[:, 2] > 0.3)
    z = pts[on_table, 2]
    assert on_table.sum() > 100_000
    assert np.ptp(z) <= 0.002
    assert abs(np.median(z) - world.table_height) <= 0.002


def test_object_pixels_backproject_inside_their_aabb(scene):
    _, obs = scene
    for o in obs.objects:
        pts = backproject(obs, obs.seg == o.id)
        lo, hi = np.array(o.aabb_min) - 0.003, np.array(o.aabb_max) + 0.003
        inside = np.all((pts >= lo) & (pts <= hi), axis=1)
        assert inside.mean() >= 0.995, (o.name, inside.mean())


def test_rendered_depth_matches_ray_casts(scene):
    world, obs = scene
    rng = np.random.default_rng(0)
    H, W = obs.shape
    # half the rays on objects, half anywhere
    obj_v, obj_u = np.nonzero(obs.seg >= 0)
    pick = rng.choice(len(obj_u), 150, replace=False)
    uv = np.r_[np.c_[obj_u[pick], obj_v[pick]], np.c_[rng.integers(0, W, 150), rng.integers(0, H, 150)]]
    start, end = world.camera.pixel_rays(uv.astype(float))
    hits = world.client.rayTestBatch(start.tolist(), end.tolist())
    R, t = obs.T_world_cam[:3, :3], obs.T_world_cam[:3, 3]
    errs = []
    for (u, v), h in zip(uv, hits):
        if h[0] < 0:
            continue
        z_ray = (R.T @ (np.array(h[3]) - t))[2]
        d = float(obs.depth[v, u])
        # skip pixels on a depth discontinuity, where the pixel footprint straddles two surfaces
        win = obs.depth[max(v - 1, 0) : v + 2, max(u - 1, 0) : u + 2]
        if np.ptp(win) > 0.01:
            continue
        errs.append(abs(z_ray - d))
    assert len(errs) > 200
    assert max(errs) <= 0.002, max(errs)


def test_segmentation_agrees_with_ray_cast_bodies(scene):
    world, obs = scene
    v, u = np.nonzero(obs.seg >= 0)
    idx = np.random.default_rng(1).choice(len(u), 100, replace=False)
    start, end = world.camera.pixel_rays(np.c_[u[idx], v[idx]].astype(float))
    hits = world.client.rayTestBatch(start.tolist(), end.tolist())
    body_of = {o.id: o.body_id for o in obs.objects}
    agree = [h[0] == body_of[obs.seg[v[i], u[i]]] for i, h in zip(idx, hits)]
    assert np.mean(agree) >= 0.95


def test_reset_is_deterministic_and_worlds_are_independent():
    a = World(SimConfig(num_objects=3, object_split="test"))
    b = World(SimConfig(num_objects=2, object_split="train"))
    try:
        o1 = a.reset(seed=11)
        b.reset(seed=5)
        b.step(50)
        a.reset(seed=12)  # a different scene in between
        o2 = a.reset(seed=11)
        for name in ("rgb", "depth", "seg"):
            assert np.array_equal(getattr(o1, name), getattr(o2, name)), name
        assert [o.name for o in o1.objects] == [o.name for o in o2.objects]
        o3 = a.reset(seed=12)
        assert not np.array_equal(o1.depth, o3.depth)
    finally:
        a.close()
        b.close()


def test_depth_noise_is_seeded():
    cfg = SimConfig(num_objects=0)
    from dataclasses import replace

    cfg = replace(cfg, camera=replace(cfg.camera, depth_noise_std=0.001))
    w = World(cfg)
    try:
        d1 = w.reset(seed=2).depth
        d2 = w.reset(seed=2).depth
        d3 = w.reset(seed=3).depth
        assert np.array_equal(d1, d2)
        assert not np.array_equal(d1, d3)
        assert 0.0005 < float(np.std(d1 - d3)) / math.sqrt(2) < 0.002
    finally:
        w.close()


def test_ik_reaches_random_targets(empty_world):
    world, _ = empty_world
    robot, c = world.robot, world.client
    rng = np.random.default_rng(0)
    for _ in range(50):
        p = [rng.uniform(0.35, 0.70), rng.uniform(-0.25, 0.25), rng.uniform(0.45, 0.75)]
        q = c.getQuaternionFromEuler([math.pi + rng.uniform(-0.3, 0.3), rng.uniform(-0.2, 0.2), rng.uniform(-1.5, 1.5)])
        robot.home()
        robot.move_tcp(p, q)
        pp, qq = robot.tcp_pose()
        assert np.linalg.norm(pp - p) <= 0.005
        assert quat_angle(qq, q) <= math.radians(3.0)
    robot.home()


def test_ik_list_lengths_and_state_restored(empty_world):
    world, _ = empty_world
    before = world.robot.joint_positions()
    q = world.robot.ik([0.5, 0.1, 0.6], [1, 0, 0, 0])
    assert q.shape == (9,)
    assert np.array_equal(before, world.robot.joint_positions())


def test_top_down_grasp_and_lift_of_a_box():
    w = World(SimConfig(num_objects=0))
    try:
        w.reset(seed=0)
        c, r = w.client, w.robot
        col = c.createCollisionShape(c.GEOM_BOX, halfExtents=[0.02, 0.025, 0.04])
        box = c.createMultiBody(0.1, col, -1, [0.55, 0.0, 0.44])
        c.changeDynamics(box, -1, lateralFriction=0.8)
        w.step(60)
        down = [1.0, 0.0, 0.0, 0.0]
        assert r.move_tcp([0.55, 0.0, 0.60], down)
        r.open_gripper()
        r.follow_cartesian(np.linspace([0.55, 0, 0.60], [0.55, 0, 0.445], 150), down)
        width = r.close_gripper(force=40.0)
        assert abs(width - 0.05) < 0.004  # the fingers stop on the 5 cm box
        r.follow_cartesian(np.linspace([0.55, 0, 0.445], [0.55, 0, 0.65], 200), down)
        assert w.is_grasped(box)
        # release: it falls, the check fails
        r.open_gripper()
        assert not w.is_grasped(box)
    finally:
        w.close()


@pytest.mark.parametrize(
    "kwargs, exc, needle",
    [
        ({"object_split": "bogus"}, ConfigError, "bogus"),
        ({"num_objects": -1}, ConfigError, "num_objects"),
        ({"num_objects": 1, "objects": ("random_urdfs/nope",)}, AssetError, "nope"),
    ],
)
def test_bad_config_raises_named_rtg_error(kwargs, exc, needle):
    with pytest.raises(exc) as info:
        World(SimConfig(**kwargs))
    assert needle in str(info.value)
    assert isinstance(info.value, RtgError)


def test_close_twice_and_use_after_close():
    w = World(SimConfig(num_objects=0))
    w.reset(seed=0)
    w.close()
    w.close()
    with pytest.raises(RtgError):
        w.capture()
