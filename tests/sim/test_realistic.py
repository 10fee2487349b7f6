"""The realistic scene: determinism, the drawn ranges, objects resting on the drawn table and in view, ground
truth that counts objects only, the robot clear of everything, and a grasp on the drawn table."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rtg.errors import ConfigError
from rtg.sim import SimConfig, World
from rtg.sim.config import RealisticSceneConfig

SEEDS = range(8)


@pytest.fixture(scope="module")
def scenes():
    """(world, seed, observation, rendered body ids) of a few realistic scenes, one world reused."""
    world = World(SimConfig(num_objects=3, scene="realistic"))
    out = []
    for s in SEEDS:
        obs = world.reset(s)
        body = world.camera.render(world.client, light_direction=world._light, shadow=True).body
        out.append(
            {"seed": s, "obs": obs, "body": body, "table_id": world.table_id, "floor_id": world.floor_id,
             "furniture": list(world.furniture_ids), "robot": world.robot.body_id, "target": world.camera.config.target,
             "clear": _robot_clearances(world)}
        )
    yield out
    world.close()


def _robot_clearances(world) -> float:
    """Smallest distance from the robot to the table or an object, metres (capped at 5 cm)."""
    c = world.client
    d = 0.05
    for b in [world.table_id, *world.object_ids]:
        pts = c.getClosestPoints(world.robot.body_id, b, 0.05)
        d = min([d, *[p[8] for p in pts]])
    return d


def test_same_seed_same_scene_in_any_world():
    cfg = SimConfig(num_objects=2, scene="realistic")
    with World(cfg) as a, World(cfg) as b:
        o1 = a.reset(4)
        a.reset(5)
        o2 = a.reset(4)
        o3 = b.reset(4)
        for o in (o2, o3):
            for name in ("rgb", "depth", "seg", "K", "T_world_cam"):
                assert np.array_equal(getattr(o1, name), getattr(o, name)), name
            assert o.conditions == o1.conditions
            assert o.table_center_xy == o1.table_center_xy and o.table_extent == o1.table_extent
        assert not np.array_equal(o1.depth, a.reset(5).depth)


def test_drawn_camera_poses_and_intrinsics_lie_in_their_ranges(scenes):
    rc = RealisticSceneConfig()
    for sc in scenes:
        obs, cond = sc["obs"], sc["obs"].conditions
        axis = obs.T_world_cam[:3, 2]
        tilt = math.degrees(math.acos(-axis[2]))
        assert abs(tilt - cond["camera_tilt_deg"]) < 1e-6
        assert rc.tilt_deg[0] <= tilt <= rc.tilt_deg[1]
        dist = float(np.linalg.norm(obs.T_world_cam[:3, 3] - np.asarray(sc["target"])))
        assert abs(dist - cond["camera_distance"]) < 1e-9 and rc.distance[0] <= dist <= rc.distance[1]
        assert rc.fy[0] <= obs.K[0, 0] == obs.K[1, 1] <= rc.fy[1]
        assert abs(sc["target"][2] - obs.table_height) < 1e-9  # aimed at the table top
        assert rc.table_height[0] <= obs.table_height <= rc.table_height[1]
        assert set(cond) >= {"camera_tilt_deg", "camera_distance", "noise", "robot_in_view"}
    tilts = [sc["obs"].conditions["camera_tilt_deg"] for sc in scenes]
    azimuths = [sc["obs"].conditions["camera_azimuth_deg"] for sc in scenes]
    assert max(tilts) - min(tilts) > 20 and max(azimuths) - min(azimuths) > 90  # they do vary


def test_objects_rest_on_the_table_inside_its_extent_and_in_view(scenes):
    for sc in scenes:
        obs = sc["obs"]
        (cx, cy), (ex, ey) = obs.table_center_xy, obs.table_extent
        for o in obs.objects:
            lo, hi = np.array(o.aabb_min), np.array(o.aabb_max)
            assert abs(lo[2] - obs.table_height) < 0.01, (sc["seed"], o)
            c = 0.5 * (lo + hi)
            assert abs(c[0] - cx) < ex and abs(c[1] - cy) < ey, (sc["seed"], o)
            assert (obs.seg == o.id).sum() > 30, (sc["seed"], o)


def test_segmentation_counts_objects_only(scenes):
    for sc in scenes:
        obs, body = sc["obs"], sc["body"]
        assert set(np.unique(obs.seg)) <= {-1, *[o.id for o in obs.objects]}
        for other in [sc["table_id"], sc["floor_id"], sc["robot"], *sc["furniture"]]:
            assert np.all(obs.seg[body == other] == -1)
        for o in obs.objects:
            assert np.array_equal(obs.seg == o.id, body == o.body_id)


def test_scene_shows_floor_and_table_edge_and_some_robot_and_furniture(scenes):
    floor = [(sc["body"] == sc["floor_id"]).mean() for sc in scenes]
    assert sum(f > 0.02 for f in floor) >= len(scenes) // 2  # the floor beyond the table, mostly
    assert any(sc["obs"].conditions["robot_in_view"] for sc in scenes)
    assert any(np.isin(sc["body"], sc["furniture"]).any() for sc in scenes)
    assert all((sc["body"] == sc["table_id"]).mean() > 0.05 for sc in scenes)


def test_the_robot_touches_neither_table_nor_objects(scenes):
    for sc in scenes:
        assert sc["clear"] > 0.005, sc["seed"]


def test_sensor_noise_on_means_holes_and_off_means_exact_depth(scenes):
    on = [sc for sc in scenes if sc["obs"].conditions["noise"]]
    off = [sc for sc in scenes if not sc["obs"].conditions["noise"]]
    assert on and off
    for sc in on:
        assert 0.005 < float((sc["obs"].depth == 0).mean()) < 0.5
    for sc in off:
        # noise off: exact depth, holes only where the render hit nothing (no return, as a sensor)
        nothing = sc["obs"].depth == 0
        assert nothing.mean() < 0.5 and not (nothing & (sc["obs"].seg >= 0)).any()


def test_table_pixels_backproject_inside_the_drawn_table(scenes):
    for sc in scenes:
        obs = sc["obs"]
        v, u = np.nonzero((sc["body"] == sc["table_id"]) & (obs.depth > 0))
        z = obs.depth[v, u].astype(np.float64)
        pc = np.stack([(u - obs.K[0, 2]) / obs.K[0, 0] * z, (v - obs.K[1, 2]) / obs.K[1, 1] * z, z])
        pw = (obs.T_world_cam[:3, :3] @ pc).T + obs.T_world_cam[:3, 3]
        top = pw[np.abs(pw[:, 2] - obs.table_height) < 0.01]
        assert len(top) > 0.3 * len(pw)
        (cx, cy), (ex, ey) = obs.table_center_xy, obs.table_extent
        inside = (np.abs(top[:, 0] - cx) < ex + 0.01) & (np.abs(top[:, 1] - cy) < ey + 0.01)
        assert inside.mean() > 0.99


def test_top_down_grasp_and_lift_on_the_drawn_table():
    w = World(SimConfig(num_objects=0, scene="realistic"))
    try:
        w.reset(seed=3)
        c, r, h = w.client, w.robot, w.table_height
        x = w.table_center_xy[0] - w.table_extent[0] + 0.25  # within the workspace, on the table
        col = c.createCollisionShape(c.GEOM_BOX, halfExtents=[0.02, 0.025, 0.04])
        box = c.createMultiBody(0.1, col, -1, [x, 0.0, h + 0.04])
        c.changeDynamics(box, -1, lateralFriction=0.8)
        w.step(60)
        down = [1.0, 0.0, 0.0, 0.0]
        assert r.move_tcp([x, 0.0, h + 0.20], down)
        r.open_gripper()
        r.follow_cartesian(np.linspace([x, 0, h + 0.20], [x, 0, h + 0.045], 150), down)
        assert abs(r.close_gripper(force=40.0) - 0.05) < 0.004
        r.follow_cartesian(np.linspace([x, 0, h + 0.045], [x, 0, h + 0.25], 200), down)
        assert w.is_grasped(box)
    finally:
        w.close()


def test_bad_scene_settings_raise_config_error():
    with pytest.raises(ConfigError, match="scene"):
        SimConfig(scene="kitchen")
    with pytest.raises(ConfigError, match="tilt_deg"):
        RealisticSceneConfig(tilt_deg=(10.0, 5.0))
    with pytest.raises(ConfigError, match="robot_in_view"):
        RealisticSceneConfig(robot_in_view=2.0)
