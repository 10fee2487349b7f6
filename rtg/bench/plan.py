"""Seconds from files to grasp: ``rtg plan`` on 640×480 images written from seeded World scenes.

Each scene's depth (16-bit PNG, millimetres), colour (PNG) and intrinsics (JSON) are written to a temporary
folder and planned on with :func:`rtg.planning.plan_files`, the model loaded once (the warm case of a
long-running process; the cost of a fresh process — torch import and checkpoint load — is timed separately).
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from rtg.jsonio import write_json

__all__ = ["run_plan_benchmark"]


def _write_scene(seed: int, folder: Path, scene: str) -> tuple[Path, Path, Path]:
    import cv2

    from rtg.sim import SimConfig, World

    with World(SimConfig(num_objects=3, object_split="test", scene=scene)) as w:
        obs = w.reset(seed=seed)
    depth = folder / f"depth_{seed}.png"
    color = folder / f"color_{seed}.png"
    K = folder / f"K_{seed}.json"
    d = np.where(np.isfinite(obs.depth), obs.depth, 0.0)  # holes: 0, as sensors write them
    cv2.imwrite(str(depth), np.round(d * 1000.0).astype(np.uint16))
    cv2.imwrite(str(color), obs.rgb[..., ::-1])
    write_json(obs.K, K, indent=None)
    return depth, color, K


def run_plan_benchmark(scenes: int = 5, searches: tuple[str, ...] = ("ucb", "ei", "random", "cem"),
                       budget: int = 50, seed: int = 0, scene: str = "tabletop") -> dict[str, Any]:
    """Median ``timings`` per search over ``scenes`` scenes; keys ``searches`` ({search: {stage: s}}),
    ``model_load_seconds``, ``grasps_found`` and ``top_down_views`` per search, ``quality`` per search (the
    network's quality of the grasp found: ``mean`` over the scenes with a grasp, ``per_scene``, NaN without
    one), ``config``.

    Args:
        scenes: 640×480 World scenes planned on (3 test objects each); scene i uses seed ``seed + i``.
        searches: grasp search methods timed, each on every scene.
        budget: grasps tried per search.
        seed: seed of the first scene.
        scene: the simulator's scene kind, ``"tabletop"`` or ``"realistic"`` (drawn cameras up to 60° from the
            table's normal, sensor noise and holes: the planner then often plans in its top-down view).
    """
    t0 = time.perf_counter()
    from rtg.grasp_net import QualityModel

    model = QualityModel.load()
    load_s = time.perf_counter() - t0
    from rtg.planning import plan_files

    out: dict[str, Any] = {"config": {"scenes": scenes, "budget": budget, "seed": seed, "searches": list(searches),
                                      "scene": scene},
                           "model_load_seconds": load_s, "searches": {}, "grasps_found": {}, "top_down_views": {},
                           "quality": {}}
    with tempfile.TemporaryDirectory() as tmp:
        files = [_write_scene(seed + i, Path(tmp), scene) for i in range(scenes)]
        for s in searches:
            rows, found, top, quality = [], 0, 0, []
            for i, (d, c, k) in enumerate(files):
                r, _ = plan_files(d, k, c, model=model, search=s, budget=budget, rng=i)
                rows.append(r.timings)
                found += int(r.grasp is not None)
                quality.append(np.nan if r.quality is None else float(r.quality))
                top += int(r.view == "top_down")
            out["top_down_views"][s] = top
            keys = sorted({k for t in rows for k in t})
            out["searches"][s] = {k: float(np.median([t.get(k, 0.0) for t in rows])) for k in keys}
            out["grasps_found"][s] = found
            out["quality"][s] = {"mean": float(np.nanmean(quality)) if found else None, "per_scene": quality}
    return out
