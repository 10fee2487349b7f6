"""Throughput of the grasp stage on simulated scenes (for ``rtg bench``-style reports).

:func:`bench_grasp` renders a few scenes with :class:`rtg.sim.World`, samples antipodal grasps on every
object and times, on the same grasps in the same run: the crop, the sampler, the collision check, the
nominal Ferrari–Canny metric (contacts + ε) and the robust metric with its defaults and with a cheaper
setting (4 cone edges, 2 × 2 rays per pad). The robust figures are also given as ratios to the nominal
metric measured in the same run, since these machines are shared and absolute rates drift with load.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from rtg.grasp.antipodal import sample_antipodal
from rtg.grasp.contacts import find_contacts, gripper_collides
from rtg.grasp.crop import extract_crops
from rtg.grasp.geometry import image_grasp_to_pose
from rtg.grasp.quality import characteristic_length, evaluate_grasp, ferrari_canny
from rtg.grasp.wrench import WrenchModel

__all__ = ["bench_grasp"]


def _rate(n: int, seconds: float) -> float:
    return float(n / seconds) if seconds > 0 else float("inf")


def bench_grasp(
    *,
    scenes: int = 2,
    grasps_per_object: int = 40,
    num_objects: int = 3,
    object_split: str = "test",
    n_samples: int = 10,
    seed: int = 0,
    metric_thresh: float = 0.002,
) -> dict[str, Any]:
    """Measure grasp-stage throughput on one core.

    Args:
        scenes: scenes rendered (``World.reset(seed + i)``).
        grasps_per_object: antipodal grasps requested per object.
        num_objects: objects per scene.
        object_split: object split of the scenes.
        n_samples: perturbation samples of the robust metric.
        seed: base seed (scenes and generators).
        metric_thresh: label threshold for the reported positive rate.

    Returns:
        JSON-ready dict: ``n_grasps``; rates in per second (``crops_per_s``, ``sampler_grasps_per_s``,
        ``collision_checks_per_s``, ``ferrari_canny_grasps_per_s``, ``robust_grasps_per_s`` (defaults),
        ``robust_fast_grasps_per_s`` (n_edges=4, pad_rays=2)); ``robust_over_nominal_time`` ratios; label
        statistics (``force_closure_rate``, ``positive_rate`` of robust ε > ``metric_thresh``, ``collision_rate``)
        and the settings used.
    """
    from rtg.sim import SimConfig, World  # local: rtg.grasp itself does not depend on the simulator

    rng = np.random.default_rng(seed)
    default = WrenchModel.preset("default", n_samples=n_samples)
    fast = WrenchModel.preset("fast", n_samples=n_samples)
    sample_time, sampled = 0.0, 0
    crop_time, cropped = 0.0, 0
    world = World(SimConfig(num_objects=num_objects, object_split=object_split))
    results: dict[str, Any] = {}
    try:
        nominal_t = robust_t = fast_t = coll_t = 0.0
        fc_count = pos_count = coll_count = 0
        n = 0
        for s in range(scenes):
            obs = world.reset(seed=seed + s)
            bodies = [world.table_id, *world.object_ids]
            scene_items = []
            for obj in obs.objects:
                t0 = time.perf_counter()
                g = sample_antipodal(obs.depth, obs.K, rng, grasps_per_object, mask=obs.seg == obj.id)
                sample_time += time.perf_counter() - t0
                sampled += len(g)
                if len(g):
                    t0 = time.perf_counter()
                    extract_crops(obs.depth, g)
                    crop_time += time.perf_counter() - t0
                    cropped += len(g)
                for gi in g:
                    pose = image_grasp_to_pose(gi, obs.K, obs.T_world_cam)
                    scene_items.append((obj.body_id, pose))
            # Time every stage on this scene's grasps while its bodies are in place.
            for body, pose in scene_items:
                scale = 1.0 / characteristic_length(world.client, body)
                t0 = time.perf_counter()
                ct = find_contacts(world.client, body, pose)
                ferrari_canny(ct, 0.5, torque_scale=scale)
                t1 = time.perf_counter()
                q = evaluate_grasp(world.client, body, pose, np.random.default_rng(n), model=default)
                t2 = time.perf_counter()
                evaluate_grasp(world.client, body, pose, np.random.default_rng(n), model=fast)
                t3 = time.perf_counter()
                collides = gripper_collides(world.client, pose, bodies)
                t4 = time.perf_counter()
                nominal_t += t1 - t0
                robust_t += t2 - t1
                fast_t += t3 - t2
                coll_t += t4 - t3
                fc_count += q.force_closure
                pos_count += q.robust_ferrari_canny > metric_thresh
                coll_count += collides
                n += 1
        results = {
            "n_grasps": n,
            "crops_per_s": _rate(cropped, crop_time),
            "sampler_grasps_per_s": _rate(sampled, sample_time),
            "collision_checks_per_s": _rate(n, coll_t),
            "ferrari_canny_grasps_per_s": _rate(n, nominal_t),
            "robust_grasps_per_s": _rate(n, robust_t),
            "robust_fast_grasps_per_s": _rate(n, fast_t),
            "robust_over_nominal_time": robust_t / nominal_t if nominal_t > 0 else float("nan"),
            "robust_fast_over_nominal_time": fast_t / nominal_t if nominal_t > 0 else float("nan"),
            "force_closure_rate": fc_count / max(n, 1),
            "positive_rate": pos_count / max(n, 1),
            "collision_rate": coll_count / max(n, 1),
            "settings": {
                "scenes": scenes,
                "grasps_per_object": grasps_per_object,
                "num_objects": num_objects,
                "object_split": object_split,
                "n_samples": n_samples,
                "seed": seed,
                "metric_thresh": metric_thresh,
                "robust_default": {"n_edges": default.n_edges, "pad_rays": default.pad_rays},
                "robust_fast": {"n_edges": fast.n_edges, "pad_rays": fast.pad_rays},
            },
        }
    finally:
        world.close()
    return results
