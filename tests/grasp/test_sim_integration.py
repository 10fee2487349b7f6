"""rtg.grasp on a real rtg.sim scene: camera conventions, sampler → pose → contacts, crops, metric labels."""

from __future__ import annotations

from collections.abc import Iterator

import cv2
import numpy as np
import pytest

from rtg.camera import backproject_pixels, project_points
from rtg.grasp import (
    WrenchModel,
    evaluate_grasp,
    extract_crops,
    find_contacts,
    image_grasp_to_pose,
    pose_to_image_grasp,
    sample_antipodal,
)

sim = pytest.importorskip("rtg.sim")


@pytest.fixture(scope="module")
def world_obs() -> Iterator[tuple]:
    world = sim.World(sim.SimConfig(num_objects=3, object_split="test", with_robot=False))
    try:
        yield world, world.reset(seed=3)
    finally:
        world.close()


def _cam_to_world(T: np.ndarray, pts: np.ndarray) -> np.ndarray:
    return pts @ T[:3, :3].T + T[:3, 3]


def test_backprojected_depth_matches_ray_casts(world_obs: tuple) -> None:
    # Independent reference: PyBullet ray casts from the camera centre through pixels hit the surface at the
    # back-projected point (checks K, T_world_cam and depth conventions as this package uses them).
    world, obs = world_obs
    rng = np.random.default_rng(0)
    H, W = obs.depth.shape
    uv = np.column_stack([rng.integers(40, W - 40, 40), rng.integers(40, H - 40, 40)]).astype(np.float64)
    z = obs.depth[uv[:, 1].astype(int), uv[:, 0].astype(int)].astype(np.float64)
    pts = _cam_to_world(obs.T_world_cam, backproject_pixels(uv, z, obs.K))
    origin = obs.T_world_cam[:3, 3]
    ends = origin + (pts - origin) * 1.2
    hits = world.client.rayTestBatch([origin.tolist()] * len(pts), ends.tolist())
    hit_pos = np.array([h[3] for h in hits])
    ok = np.array([h[0] >= 0 for h in hits])
    assert ok.mean() > 0.9
    # Depth is rendered on a float z-buffer: allow 3 mm.
    np.testing.assert_allclose(hit_pos[ok], pts[ok], atol=3e-3)


def test_sampled_grasps_touch_their_object(world_obs: tuple) -> None:
    world, obs = world_obs
    rng = np.random.default_rng(1)
    total = found = 0
    for obj in obs.objects:
        mask = obs.seg == obj.id
        g = sample_antipodal(obs.depth, obs.K, rng, 20, mask=mask)
        for gi in g:
            pose = image_grasp_to_pose(gi, obs.K, obs.T_world_cam)
            np.testing.assert_allclose(pose_to_image_grasp(pose, obs.K, obs.T_world_cam), gi, atol=1e-7)
            ct = find_contacts(world.client, obj.body_id, pose)
            total += 1
            if ct is None:
                continue
            found += 1
            # The contacts project near the grasp's jaw line in the image, inside the object's silhouette
            # grown by a few pixels (contacts lie on the object's sides).
            T_cam_world = np.linalg.inv(obs.T_world_cam)
            uvc = project_points(_cam_to_world(T_cam_world, ct.points), obs.K)
            near = cv2.dilate(mask.astype(np.uint8), np.ones((15, 15), np.uint8)) > 0
            iu = np.clip(np.rint(uvc).astype(int), 0, [obs.depth.shape[1] - 1, obs.depth.shape[0] - 1])
            assert np.all(near[iu[:, 1], iu[:, 0]])
    assert total >= 20
    assert found / total > 0.6


def test_crops_and_labels_on_a_scene(world_obs: tuple) -> None:
    world, obs = world_obs
    rng = np.random.default_rng(2)
    per_obj = [(sample_antipodal(obs.depth, obs.K, rng, 20, mask=obs.seg == o.id), o) for o in obs.objects]
    g, obj = max(per_obj, key=lambda t: len(t[0]))
    assert len(g) > 0
    crops = extract_crops(obs.depth, g)
    assert crops.shape == (len(g), 32, 32, 1) and np.all(np.isfinite(crops))
    # The crop centre (mean of the 2 x 2 central pixels = 6 x 6 full-resolution pixels) is the object's depth.
    centre = crops[:, 15:17, 15:17, 0].mean(axis=(1, 2))
    ref = np.array([obs.depth[int(round(v)) - 3 : int(round(v)) + 3, int(round(u)) - 3 : int(round(u)) + 3].mean()
                    for u, v in g[:, :2]])
    np.testing.assert_allclose(centre, ref, atol=0.01)
    q = [evaluate_grasp(world.client, obj.body_id, image_grasp_to_pose(gi, obs.K, obs.T_world_cam), rng,
                        model=WrenchModel(n_samples=4)) for gi in g]
    eps = np.array([x.robust_ferrari_canny for x in q])
    assert np.all(eps >= 0) and np.all(np.isfinite(eps))
