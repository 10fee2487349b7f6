"""Seconds from files to grasp: ``rtg plan`` on 640×480 images written from seeded World scenes.

Each scene's depth (16-bit PNG, millimetres), colour (PNG) and intrinsics (JSON) are written to a temporary
folder and planned on with :func:`rtg.planning.plan_files`, the model loaded once (the warm case of a
long-running process; the cost of a fresh process — torch import and checkpoint load — is timed separately).
Each plan is repeated and the fastest repeat of each scene counts, as ``timeit`` reports the best of its
repeats: on a shared machine a plan is only ever slowed by what else runs, never sped up.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from rtg.errors import ConfigError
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
                       budget: int = 50, seed: int = 0, scene: str = "tabletop", repeats: int = 3) -> dict[str, Any]:
    """Median ``timings`` per search over ``scenes`` scenes, each scene's fastest of ``repeats`` identical plans.

    Keys: ``searches`` ({search: {stage: s}}, the stage medians over the scenes of each scene's fastest
    repeat), ``total_all_repeats`` ({search: median total over every plan, repeats included}: the figure with
    whatever else the machine did meanwhile), ``model_load_seconds``, ``grasps_found`` and ``top_down_views``
    per search, ``quality`` per search (the network's quality of the grasp found: ``mean`` over the scenes with
    a grasp, ``per_scene``, NaN without one), ``deterministic`` (every repeat found the same grasp), ``config``.

    A plan is deterministic (same seed, same grasp), so its repeats do the same work: the fastest is the one
    least slowed by other processes on the machine, whose speed drifts by ±20 % within minutes.

    Args:
        scenes: 640×480 World scenes planned on (3 test objects each); scene i uses seed ``seed + i``.
        searches: grasp search methods timed, each on every scene.
        budget: grasps tried per search.
        seed: seed of the first scene.
        scene: the simulator's scene kind, ``"tabletop"`` or ``"realistic"`` (drawn cameras up to 60° from the
            table's normal, sensor noise and holes: the planner then often plans in its top-down view).
        repeats: plans per scene and search (≥ 1), all methods in turn within each repeat.

    Raises:
        ConfigError: ``repeats`` < 1 or ``scenes`` < 1.
    """
    if repeats < 1 or scenes < 1:
        raise ConfigError(f"run_plan_benchmark: scenes >= 1 and repeats >= 1 expected, found {scenes}, {repeats}")
    t0 = time.perf_counter()
    from rtg.grasp_net import QualityModel

    model = QualityModel.load()
    load_s = time.perf_counter() - t0
    from rtg.planning import plan_files

    out: dict[str, Any] = {"config": {"scenes": scenes, "budget": budget, "seed": seed, "searches": list(searches),
                                      "scene": scene, "repeats": repeats},
                           "model_load_seconds": load_s, "searches": {}, "total_all_repeats": {}, "grasps_found": {},
                           "top_down_views": {}, "quality": {}, "deterministic": True}
    with tempfile.TemporaryDirectory() as tmp:
        files = [_write_scene(seed + i, Path(tmp), scene) for i in range(scenes)]
        # scene by scene, every method on it in turn: a drift of the machine's speed hits the methods alike
        results: dict[str, list[Any]] = {s: [] for s in searches}
        every: dict[str, list[float]] = {s: [] for s in searches}
        for i, (d, c, k) in enumerate(files):
            runs: dict[str, list[Any]] = {s: [] for s in searches}
            for _ in range(repeats):
                for s in searches:
                    runs[s].append(plan_files(d, k, c, model=model, search=s, budget=budget, rng=i)[0])
            for s in searches:
                rs = runs[s]
                every[s].extend(r.timings["total"] for r in rs)
                out["deterministic"] &= all(_same_grasp(r, rs[0]) for r in rs)
                results[s].append(min(rs, key=lambda r: r.timings["total"]))
        for s in searches:
            out["total_all_repeats"][s] = float(np.median(every[s]))
            rs = results[s]
            rows = [r.timings for r in rs]
            found = sum(int(r.grasp is not None) for r in rs)
            quality = [np.nan if r.quality is None else float(r.quality) for r in rs]
            out["top_down_views"][s] = sum(int(r.view == "top_down") for r in rs)
            keys = sorted({k for t in rows for k in t})
            out["searches"][s] = {k: float(np.median([t.get(k, 0.0) for t in rows])) for k in keys}
            out["grasps_found"][s] = found
            out["quality"][s] = {"mean": float(np.nanmean(quality)) if found else None, "per_scene": quality}
    return out


def _same_grasp(a: Any, b: Any) -> bool:
    """Whether two plan results found the same grasp (both none, or equal (u, v, z, θ) and quality)."""
    if a.grasp is None or b.grasp is None:
        return a.grasp is None and b.grasp is None
    return bool(a.grasp == b.grasp and a.quality == b.quality)


def _jaw_check(mask: np.ndarray, u: float, v: float, theta: float, half_px: float) -> tuple[bool, bool, float]:
    """Along the jaw line through (u, v) at angle θ in an image with the object's ``mask`` (H, W) bool:
    (centre on the mask, both fingertips at ``half_px`` from the centre off it, the mask's extent along the line
    through the centre in pixels).

    The mask's holes are filled first: a pixel without depth inside the object (a dark or shiny patch, a
    shadow of the top-down view) is part of the object, so it neither ends its extent nor counts as a place
    where a fingertip is off it.
    """
    from scipy import ndimage

    mask = ndimage.binary_fill_holes(np.asarray(mask, dtype=bool))
    H, W = mask.shape

    def on(t: float) -> bool:
        x, y = int(round(u + t * np.cos(theta))), int(round(v + t * np.sin(theta)))
        return bool(0 <= x < W and 0 <= y < H and mask[y, x])

    centre = on(0.0)
    tips_off = not on(half_px) and not on(-half_px)
    extent = 0.0
    if centre:
        for sign in (1.0, -1.0):
            t = 0.0
            while t < 4 * half_px and on(sign * (t + 0.5)):
                t += 0.5
            extent += t
    return centre, tips_off, extent


def run_real_plan_benchmark(folder: str, *, search: str = "ucb", budget: int = 50, seed: int = 0,
                            margin_px: int = 12) -> dict[str, Any]:
    """Each object of recorded frames planned on alone: a workspace around it, ``--query largest``.

    For every object discovery finds on each frame (``NAME-color.png`` / ``NAME-depth.png`` pairs and
    ``camera_params.json``, :func:`rtg.bench.detect.load_real_frame`), the planner runs again with
    ``DiscoveryConfig.workspace_px`` set to the object's bounding box grown by ``margin_px`` — the single-object
    case, on real depth. Without ground-truth masks the grasp is judged against rtg's own mask of the object:
    the target is the object (mask IoU ≥ 0.5 with it), and, in the image the grasp was planned in (the
    top-down view's own mask of the object there), the grasp's centre pixel lies on the mask and both fingertips
    at the gripper's opening (± width / 2 along the jaw line at the grasp's depth) lie off it: the jaws
    straddle it. An object wider than the opening along the jaw line cannot be straddled (a rim or an edge
    grasp): ``narrower_than_opening`` says which were not.

    Args:
        folder: the frames' folder (e.g. ``../shared/real/tabletop-realsense``).
        search: grasp search method.
        budget: grasps tried per plan.
        seed: seed of discovery and search.
        margin_px: pixels added on each side of an object's bounding box for its workspace.

    Returns:
        ``{"folder", "objects": [{"frame", "object" (index in the frame's detections, left to right), "bbox",
        "target_is_object", "iou", "centre_on_mask", "jaws_straddle", "extent_along_jaws_m" (the mask's
        extent along the jaw line through the centre), "narrower_than_opening", "quality", "view", "reason",
        "seconds"}], "n_objects", "planned", "target_is_object", "centre_on_mask", "jaws_straddle",
        "narrower_than_opening", "straddled_of_narrower" (counts), "config"}``.
    """
    import dataclasses
    import glob
    import os

    import cv2

    from rtg.bench.detect import load_real_frame
    from rtg.detect.metrics import mask_iou
    from rtg.detect.query import Query
    from rtg.grasp_net import QualityModel
    from rtg.planning import Planner, PlannerConfig

    cv2.setNumThreads(1)
    model = QualityModel.load()
    base = PlannerConfig(search=search, budget=budget)
    names = sorted(os.path.basename(p)[: -len("-color.png")] for p in glob.glob(os.path.join(folder, "*-color.png")))
    rows: list[dict[str, Any]] = []
    for name in names:
        rgb, depth, K = load_real_frame(folder, name)
        H, W = depth.shape
        located = Planner(base, model=model).locate(depth, K, rgb, rng=seed)
        for i, det in enumerate(located.detections):
            x0, y0, x1, y1 = det.bbox
            u0, v0 = max(x0 - margin_px, 0), max(y0 - margin_px, 0)
            u1, v1 = min(x1 + margin_px, W - 1), min(y1 + margin_px, H - 1)
            poly = ((float(u0), float(v0)), (float(u1), float(v0)), (float(u1), float(v1)), (float(u0), float(v1)))
            cfg = dataclasses.replace(base, discovery=dataclasses.replace(base.discovery, workspace_px=poly))
            t = time.perf_counter()
            planner = Planner(cfg, model=model)
            r = planner.plan(depth, K, rgb, query=Query(), rng=seed)
            row: dict[str, Any] = {"frame": name, "object": i, "bbox": [int(v) for v in det.bbox],
                                   "seconds": time.perf_counter() - t, "reason": r.reason, "view": r.view,
                                   "quality": r.quality, "iou": None, "target_is_object": False,
                                   "centre_on_mask": False, "jaws_straddle": False}
            if r.grasp is not None and r.detection is not None and r.view_grasp is not None:
                iou = float(mask_iou(r.detection.mask, det.mask))
                g = r.view_grasp
                # judged where it was planned: the object's mask in that view (the same seed, the same problem)
                mask = planner.search_problem(depth, K, rgb, query=Query(), rng=seed).mask
                fx = float(np.asarray(r.view_K)[0, 0])
                half_px = 0.5 * cfg.gripper_width * fx / g.z
                centre, off, extent_px = _jaw_check(mask, g.u, g.v, g.theta, half_px)
                row.update(iou=iou, target_is_object=iou >= 0.5, centre_on_mask=centre, jaws_straddle=centre and off,
                           extent_along_jaws_m=extent_px * g.z / fx,
                           narrower_than_opening=bool(centre and extent_px < 2 * half_px))
            rows.append(row)
    planned = [r for r in rows if r["quality"] is not None]
    return {"folder": folder, "objects": rows, "n_objects": len(rows), "planned": len(planned),
            "target_is_object": sum(r["target_is_object"] for r in rows),
            "centre_on_mask": sum(r["centre_on_mask"] for r in rows),
            "jaws_straddle": sum(r["jaws_straddle"] for r in rows),
            "narrower_than_opening": sum(bool(r.get("narrower_than_opening")) for r in rows),
            "straddled_of_narrower": sum(bool(r.get("narrower_than_opening")) and r["jaws_straddle"] for r in rows),
            "config": {"search": search, "budget": budget, "seed": seed, "margin_px": margin_px}}
