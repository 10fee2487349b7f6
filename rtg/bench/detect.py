"""The discovery benchmark behind ``rtg bench detect``.

Scenes of ``min_objects``–``max_objects`` objects are built with :class:`rtg.sim.World` (imported lazily:
the detector itself never needs the simulator); PyBullet's segmentation (``Observation.seg``) is the ground
truth. Each scene is scored three ways on the same frame:

* ``grabcut``: :class:`GrabCutDiscovery` with the colour image (the pipeline's detector);
* ``depth_seed``: the same depth seeding without GrabCut (``refine=False``), so that GrabCut's
  contribution is measured, not assumed;
* ``grabcut_depth_only``: GrabCut on the normal/height image, no colour (a depth-only camera).

Per scene a *preferred object* is queried, cycling through the query kinds ``color`` (a random object whose
colour is unique among the visible objects), ``largest`` (largest visible metric area) and ``nearest`` (3-D
centroid nearest the camera); a kind whose ground truth is ambiguous (two objects within 10 % in area /
1 cm in distance) falls back to ``color``. The preferred object counts as discovered when the detection
:func:`select` returns has IoU ≥ ``iou_threshold`` with its ground-truth mask. Colour queries cannot be
asked of depth-only detections; that variant is asked ``largest``/``nearest`` only.

Timings are the process CPU time of ``discover`` (OpenCV limited to one thread): ms per image and ms per
ground-truth object.

With ``scene="realistic"`` (:class:`rtg.sim.config.RealisticSceneConfig`: drawn cameras, tables, floor,
furniture, the robot in view, the depth-sensor model) the report adds ``breakdown``: the same scores per
condition of the scene — camera tilt from the table normal (:data:`TILT_BINS`), depth-sensor noise on/off and
robot in view or not. A detector that raises anything but a ``DetectionError`` is scored as finding nothing and
counted in ``exceptions`` (the type and message go to ``failures``).
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field

import numpy as np

from rtg.detect.discovery import DiscoveryConfig, GrabCutDiscovery
from rtg.detect.metrics import boundary_prf, mask_iou, masks_from_labels, match_masks, overlap_prf
from rtg.detect.query import Query, select
from rtg.errors import ConfigError, DetectionError, DetectionFailed

__all__ = ["DetectBenchConfig", "run_detect_benchmark", "run_real_frames", "load_real_frame", "VARIANTS", "QUERY_KINDS",
           "TILT_BINS", "condition_bins"]

VARIANTS = ("grabcut", "depth_seed", "grabcut_depth_only")
QUERY_KINDS = ("color", "largest", "nearest")
#: Camera tilt bins of the realistic scenes' breakdown, degrees from the table normal: [lo, hi).
TILT_BINS = ((0.0, 20.0), (20.0, 40.0), (40.0, 60.0))
#: Scores given per condition bin (a subset of a variant's summary).
BREAKDOWN_KEYS = ("preferred_discovery_rate", "preferred_queries", "mean_iou", "mean_gt_iou", "object_recall_at_iou",
                  "false_positives", "exceptions", "n_images", "n_objects", "n_detections")


def condition_bins(conditions: dict) -> dict[str, str]:
    """The breakdown bins of one scene from its ``Observation.conditions``: ``camera_tilt`` (``"0-20"``, …,
    ``"60+"``), ``noise`` (``"on"``/``"off"``) and ``robot_in_view`` (``"yes"``/``"no"``)."""
    tilt = float(conditions.get("camera_tilt_deg", 0.0))
    label = next((f"{lo:g}-{hi:g}" for lo, hi in TILT_BINS if lo <= tilt < hi), f"{TILT_BINS[-1][1]:g}+")
    return {
        "camera_tilt": label,
        "noise": "on" if conditions.get("noise") else "off",
        "robot_in_view": "yes" if conditions.get("robot_in_view") else "no",
    }


@dataclass(frozen=True)
class DetectBenchConfig:
    """Settings of the discovery benchmark.

    Attributes:
        scenes: number of scenes scored.
        split: object split of :class:`rtg.sim.SimConfig` (``"train"``, ``"test"``, ``"primitives"``).
        seed: master seed; scene ``i`` and its query derive from ``(seed, i)``.
        min_objects, max_objects: objects per scene, drawn uniformly.
        min_visible_px: ground-truth objects with fewer visible pixels are not scored (fully hidden ones).
        iou_threshold: IoU a discovered preferred object needs.
        max_attempts: a scene seed whose world cannot be built (an object falls off) is replaced by the
            next one, at most this many times.
        depth_only: also run the depth-only variant.
        discovery: the detector's settings (``refine`` is overridden per variant).
        width, height: camera image size, pixels (the focal length scales with the width: 525 px at 640).
        depth_noise_std: Gaussian depth noise of the simulated camera, metres (0 = the renderer's exact depth);
            in realistic scenes, of the scenes whose depth-sensor model is off.
        scene: the simulator's scene kind (:data:`rtg.sim.config.SCENES`): ``"tabletop"`` (one camera over a
            table that fills the view) or ``"realistic"`` (adds the per-condition ``breakdown``).
    """

    scenes: int = 100
    split: str = "test"
    seed: int = 0
    min_objects: int = 1
    max_objects: int = 6
    min_visible_px: int = 100
    iou_threshold: float = 0.5
    max_attempts: int = 10
    depth_only: bool = True
    discovery: DiscoveryConfig = field(default_factory=DiscoveryConfig)
    width: int = 640
    height: int = 480
    depth_noise_std: float = 0.0
    scene: str = "tabletop"

    def __post_init__(self) -> None:
        from rtg.sim.config import SCENES

        if self.scene not in SCENES:
            raise ConfigError(f"DetectBenchConfig.scene: expected one of {SCENES}, found {self.scene!r}")
        if not isinstance(self.scenes, int) or self.scenes < 1:
            raise ConfigError(f"DetectBenchConfig.scenes: expected an int >= 1, found {self.scenes!r}")
        if not 1 <= self.min_objects <= self.max_objects <= 12:
            raise ConfigError(
                "DetectBenchConfig.min_objects/max_objects: expected 1 <= min <= max <= 12, "
                f"found {self.min_objects}, {self.max_objects}"
            )
        if self.split not in ("train", "test", "primitives"):
            raise ConfigError(f"DetectBenchConfig.split: expected train, test or primitives, found {self.split!r}")
        if not 0 < self.iou_threshold < 1:
            raise ConfigError(f"DetectBenchConfig.iou_threshold: expected in (0, 1), found {self.iou_threshold}")
        if not self.depth_noise_std >= 0:
            raise ConfigError(f"DetectBenchConfig.depth_noise_std: expected >= 0 m, found {self.depth_noise_std}")
        if self.min_visible_px < 1 or self.max_attempts < 1:
            raise ConfigError("DetectBenchConfig.min_visible_px/max_attempts: expected >= 1")


@dataclass
class _Acc:
    n_images: int = 0
    n_objects: int = 0
    n_pred: int = 0
    cpu_s: float = 0.0
    wall_s: float = 0.0
    matched_iou: list[float] = field(default_factory=list)
    gt_iou: list[float] = field(default_factory=list)
    overlap_p: list[float] = field(default_factory=list)
    overlap_r: list[float] = field(default_factory=list)
    overlap_f: list[float] = field(default_factory=list)
    boundary_f: list[float] = field(default_factory=list)
    f_at_75: list[float] = field(default_factory=list)
    false_pos: int = 0
    exceptions: int = 0
    pref: dict[str, list[bool]] = field(default_factory=lambda: {k: [] for k in QUERY_KINDS})
    failures: list[dict] = field(default_factory=list)

    def summary(self) -> dict:
        allp = [x for v in self.pref.values() for x in v]
        mean = (lambda x: float(np.mean(x)) if len(x) else float("nan"))  # noqa: E731
        return {
            "preferred_discovery_rate": mean(allp),
            "preferred_discovered": int(np.sum(allp)),
            "preferred_queries": len(allp),
            "preferred_by_kind": {k: {"rate": mean(v), "n": len(v)} for k, v in self.pref.items()},
            "mean_iou": mean(self.matched_iou),
            "mean_gt_iou": mean(self.gt_iou),
            "object_recall_at_iou": mean([x >= 0.5 for x in self.gt_iou]),
            "overlap_precision": mean(self.overlap_p),
            "overlap_recall": mean(self.overlap_r),
            "overlap_f": mean(self.overlap_f),
            "overlap_f_at_75": mean(self.f_at_75),
            "boundary_f": mean(self.boundary_f),
            "false_positives": self.false_pos,
            "exceptions": self.exceptions,
            "n_images": self.n_images,
            "n_objects": self.n_objects,
            "n_detections": self.n_pred,
            "ms_per_image": 1000.0 * self.cpu_s / max(self.n_images, 1),
            "ms_per_object": 1000.0 * self.cpu_s / max(self.n_objects, 1),
            "wall_ms_per_image": 1000.0 * self.wall_s / max(self.n_images, 1),
            "failures": self.failures[:20],
        }


def _gt_geometry(depth: np.ndarray, K: np.ndarray, masks: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Metric visible area (m²) and median 3-D point distance to the camera (m) of each ground-truth mask
    (from its pixels with a depth measurement; the area scaled up by the fraction without)."""
    from rtg.camera import backproject_image

    pts = backproject_image(depth, K)
    areas, dists = [], []
    for m in masks:
        p = pts[m]
        p = p[np.all(np.isfinite(p), axis=1) & (p[:, 2] > 0)]  # sensor holes (0) carry no geometry
        z = p[:, 2].astype(np.float64)
        areas.append(float(np.sum(z * z) / (K[0, 0] * K[1, 1]) * (m.sum() / max(len(p), 1))))
        dists.append(float(np.linalg.norm(np.median(p, axis=0))) if len(p) else np.inf)
    return np.asarray(areas), np.asarray(dists)


def _make_query(kind: str, colors: list[str], areas: np.ndarray, dists: np.ndarray, rng: np.random.Generator,
                allow_color: bool = True) -> tuple[str, Query, int] | None:
    """(kind used, Query, ground-truth index) or None when nothing unambiguous can be asked."""
    n = len(colors)
    order = [kind] + [k for k in QUERY_KINDS if k != kind]
    for k in order:
        if k == "color" and allow_color:
            unique = [i for i in range(n) if colors.count(colors[i]) == 1]
            if unique:
                i = int(unique[rng.integers(len(unique))])
                return "color", Query(color=colors[i]), i
        elif k == "largest":
            idx = np.argsort(-areas)
            if n == 1 or areas[idx[0]] > 1.1 * areas[idx[1]]:
                return "largest", Query(largest=True), int(idx[0])
        elif k == "nearest":
            idx = np.argsort(dists)
            if n == 1 or dists[idx[1]] - dists[idx[0]] > 0.01:
                return "nearest", Query(nearest=True), int(idx[0])
    return None


def _score(acc: _Acc, dets, gts: list[np.ndarray], cpu: float, wall: float, query, target: int, thr: float,
           scene: dict) -> None:
    pred = [d.mask for d in dets]
    acc.n_images += 1
    acc.n_objects += len(gts)
    acc.n_pred += len(dets)
    acc.cpu_s += cpu
    acc.wall_s += wall
    m = match_masks(pred, gts)
    acc.matched_iou.extend(m.ious.tolist())
    acc.gt_iou.extend(m.gt_iou(len(gts)).tolist())
    acc.false_pos += len(m.unmatched_pred) + int(np.sum(m.ious < 0.5))
    o = overlap_prf(pred, gts)
    acc.overlap_p.append(o.precision)
    acc.overlap_r.append(o.recall)
    acc.overlap_f.append(o.f)
    acc.f_at_75.append(o.f_at_75)
    acc.boundary_f.append(boundary_prf(pred, gts).f)
    if query is None:
        return
    kind, q = query
    reason = ""
    try:
        chosen = select(dets, q)
        iou = mask_iou(chosen.mask, gts[target])
        ok = iou >= thr
        if not ok:
            reason = f"selected detection has IoU {iou:.2f}"
    except DetectionFailed as exc:
        ok, reason = False, str(exc)
    acc.pref[kind].append(bool(ok))
    if not ok:
        acc.failures.append({**scene, "query": q.describe(), "reason": reason})


def run_detect_benchmark(config: DetectBenchConfig, *, progress: bool = True) -> dict:
    """Run the benchmark and return its JSON-ready report.

    Returns:
        ``{"config": ..., "results": {variant: summary}, "grabcut_gain_mean_iou": ..., "scenes": [...]}``; each
        summary holds ``preferred_discovery_rate``, ``mean_iou`` (matched objects), ``mean_gt_iou`` (every
        object, missed = 0), ``overlap_precision/recall/f``, ``overlap_f_at_75``, ``boundary_f``,
        ``ms_per_image``, ``ms_per_object`` (CPU time, one OpenCV thread) and counts.
    """
    import cv2
    from tqdm import tqdm

    from rtg.errors import SimulationError
    from rtg.sim import CameraConfig, SimConfig, World

    cv2.setNumThreads(1)
    cam = CameraConfig(
        width=config.width,
        height=config.height,
        fy=525.0 * config.width / 640.0,
        depth_noise_std=config.depth_noise_std,
    )
    variants = [v for v in VARIANTS if config.depth_only or v != "grabcut_depth_only"]
    detectors = {
        "grabcut": GrabCutDiscovery(config.discovery.replace(refine=True)),
        "depth_seed": GrabCutDiscovery(config.discovery.replace(refine=False)),
        "grabcut_depth_only": GrabCutDiscovery(config.discovery.replace(refine=True)),
    }
    accs = {v: _Acc() for v in variants}
    realistic = config.scene == "realistic"
    by_bin: dict[tuple[str, str], dict[str, _Acc]] = {}
    worlds: dict[int, World] = {}
    scenes: list[dict] = []
    skipped: list[dict] = []
    try:
        for i in tqdm(range(config.scenes), desc="bench detect", disable=not progress):
            rng = np.random.default_rng([config.seed, i])
            n = int(rng.integers(config.min_objects, config.max_objects + 1))
            if n not in worlds:
                worlds[n] = World(SimConfig(num_objects=n, object_split=config.split, camera=cam, scene=config.scene))
            obs = None
            base = int(rng.integers(0, 2**31 - config.max_attempts))
            for a in range(config.max_attempts):
                try:
                    obs = worlds[n].reset(seed=base + a)
                    scene_seed = base + a
                    break
                except SimulationError as exc:
                    skipped.append({"scene": i, "seed": base + a, "reason": str(exc)})
            if obs is None:
                raise SimulationError(f"bench detect: no buildable scene in {config.max_attempts} seeds from {base}")
            ids, gts = masks_from_labels(obs.seg, min_px=config.min_visible_px)
            colors = [obs.objects[j].color for j in ids]
            areas, dists = _gt_geometry(obs.depth, obs.K, gts)
            kind = QUERY_KINDS[i % len(QUERY_KINDS)]
            scene = {"scene": i, "seed": scene_seed, "num_objects": n, "visible": len(ids)}
            bins = condition_bins(obs.conditions) if realistic else {}
            extra = {"conditions": obs.conditions, "bins": bins} if realistic else {}
            scenes.append({**scene, "objects": [obs.objects[j].name for j in ids], "colors": colors, **extra})
            targets = [accs] + [by_bin.setdefault(kv, {v: _Acc() for v in variants}) for kv in bins.items()]
            for v in variants:
                rgb = obs.rgb if v != "grabcut_depth_only" else None
                q = (
                    _make_query(kind, colors, areas, dists, np.random.default_rng([config.seed, i, 7]),
                                allow_color=rgb is not None)
                    if gts
                    else None
                )
                det_rng = np.random.default_rng([config.seed, i, 1])
                c0, w0 = time.process_time(), time.perf_counter()
                try:
                    dets = detectors[v].discover(rgb, obs.depth, obs.K, rng=det_rng)
                except DetectionError as exc:
                    dets = []
                    accs[v].failures.append({**scene, "reason": f"discover raised: {exc}"})
                except Exception as exc:  # noqa: BLE001 - a detector bug: scored as a miss, counted, reported
                    dets = []
                    for t in targets:
                        t[v].exceptions += 1
                    accs[v].failures.append({**scene, "reason": f"discover raised {type(exc).__name__}: {exc}"})
                cpu, wall = time.process_time() - c0, time.perf_counter() - w0
                for t in targets:
                    _score(t[v], dets, gts, cpu, wall, None if q is None else (q[0], q[1]),
                           -1 if q is None else q[2], config.iou_threshold, scene)
    finally:
        for w in worlds.values():
            w.close()
    results = {v: a.summary() for v, a in accs.items()}
    report = {
        "config": {k: (asdict(v) if k == "discovery" else v) for k, v in vars(config).items()},
        "results": results,
        "grabcut_gain_mean_iou": results["grabcut"]["mean_iou"] - results["depth_seed"]["mean_iou"],
        "grabcut_gain_mean_gt_iou": results["grabcut"]["mean_gt_iou"] - results["depth_seed"]["mean_gt_iou"],
        "skipped_seeds": skipped,
        "scenes": scenes,
    }
    if realistic:
        breakdown: dict = {v: {} for v in variants}
        for (group, label), per_variant in sorted(by_bin.items()):
            for v, acc in per_variant.items():
                summary = acc.summary()
                breakdown[v].setdefault(group, {})[label] = {k: summary[k] for k in BREAKDOWN_KEYS}
        report["breakdown"] = breakdown
    return report



def _by_eye_counts(readme: str) -> dict[str, int]:
    """Frame name -> objects on the table counted by eye, from a README table row ``| 000000 | ... | 10: ... |``."""
    import re

    out: dict[str, int] = {}
    for line in readme.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) >= 3 and re.fullmatch(r"\d{6}", cells[0]):
            m = re.match(r"(\d+)\s*:", cells[2])
            if m:
                out[cells[0]] = int(m.group(1))
    return out


def load_real_frame(folder: str, name: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One recorded frame: ``NAME-color.png`` (8-bit), ``NAME-depth.png`` (16-bit millimetres, 0 = none) and the
    folder's ``camera_params.json`` (``fx``, ``fy`` and ``x_offset``/``y_offset`` or ``cx``/``cy``, pixels).

    Returns:
        (rgb (H, W, 3) uint8, depth (H, W) float32 metres with NaN holes, K (3, 3) float64).

    Raises:
        InputError: a file is missing or unreadable.
    """
    import json
    import os

    import cv2

    from rtg.errors import InputError

    color = cv2.imread(os.path.join(folder, f"{name}-color.png"), cv2.IMREAD_COLOR)
    raw = cv2.imread(os.path.join(folder, f"{name}-depth.png"), cv2.IMREAD_UNCHANGED)
    if color is None or raw is None or raw.ndim != 2:
        raise InputError(f"real frame {name}: cannot read {name}-color.png / {name}-depth.png in {folder}")
    try:
        with open(os.path.join(folder, "camera_params.json")) as fh:
            p = json.load(fh)
        fx, fy = float(p["fx"]), float(p["fy"])
        cx = float(p.get("x_offset", p.get("cx")))
        cy = float(p.get("y_offset", p.get("cy")))
    except (OSError, KeyError, TypeError, ValueError) as exc:
        raise InputError(f"real frames: cannot read the intrinsics camera_params.json in {folder}: {exc}") from exc
    depth = raw.astype(np.float32) / 1000.0
    depth[raw == 0] = np.nan
    K = np.array([[fx, 0.0, cx], [0.0, fy, cy], [0.0, 0.0, 1.0]])
    return np.ascontiguousarray(color[..., ::-1]), depth, K


def run_real_frames(folder: str, *, discovery: DiscoveryConfig | None = None, seed: int = 0) -> dict:
    """Discovery on recorded RGB-D frames (``NAME-color.png`` / ``NAME-depth.png`` pairs and a README with the
    number of objects on the table counted by eye, as in ``../shared/real/tabletop-realsense``).

    Returns:
        ``{"folder", "frames": [{"frame", "found", "by_eye", "within" (|found - by_eye| <= max(1, 20 %)),
        "table_found", "table_area_m2", "reason", "rejected", "ms" (wall time of ``run``), "error"}],
        "within": frames within the tolerance, "n_frames", "errors": frames whose ``run`` raised}``.
    """
    import glob
    import os

    import cv2

    cv2.setNumThreads(1)
    readme = os.path.join(folder, "README.md")
    eye = _by_eye_counts(open(readme).read()) if os.path.exists(readme) else {}
    names = sorted(os.path.basename(p)[: -len("-color.png")] for p in glob.glob(os.path.join(folder, "*-color.png")))
    det = GrabCutDiscovery(discovery)
    frames = []
    for name in names:
        rgb, depth, K = load_real_frame(folder, name)
        row: dict = {"frame": name, "by_eye": eye.get(name)}
        t = time.perf_counter()
        try:
            r = det.run(rgb, depth, K, rng=seed)
        except Exception as exc:  # noqa: BLE001 - the benchmark reports any exception as a failure
            row.update(found=None, within=False, table_found=False, error=f"{type(exc).__name__}: {exc}")
            frames.append(row)
            continue
        row["ms"] = 1000.0 * (time.perf_counter() - t)
        n = len(r.detections)
        by_eye = row["by_eye"]
        row.update(found=n, table_found=r.table is not None, reason=r.reason, rejected=r.rejected, error=None,
                   table_area_m2=None if r.table is None else r.table.area_m2,
                   within=None if by_eye is None else abs(n - by_eye) <= max(1, int(0.2 * by_eye)))
        frames.append(row)
    return {
        "folder": folder,
        "frames": frames,
        "within": sum(1 for f in frames if f.get("within")),
        "n_frames": len(frames),
        "errors": sum(1 for f in frames if f.get("error")),
    }
