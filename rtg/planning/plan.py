"""Plan a grasp on a user's own depth image: discovery → selection → GQ-CNN grasp search → 6-D pose.

```python
import rtg
result = rtg.plan(depth, K, color=rgb, query=Query(color="red"), search="ucb", budget=50, rng=0)
if result.grasp is not None:
    result.grasp            # ImageGrasp (u, v, z, θ)
    result.pose_camera      # GripperPose in the camera frame (approach along the optical axis)
else:
    result.reason           # why there is no grasp (empty table, no match, no valid depth, ...)
```

Other cameras than the network's training camera
-------------------------------------------------
The GQ-CNN was trained on crops of ``train_crop_size`` = 96 pixels taken with a camera of focal length
``train_fx`` = 525 px (640×480 Primesense / the simulator's camera) and a 0.08 m jaw. The network must see
the same metric window whatever camera the user has, so that the jaw width in metres, and the object size
at a given depth, look the same in the 32×32 input. :func:`rtg.grasp.extract_crops` takes the window side
as ``crop_size``, so the planner scales the window with the focal length instead of resampling the image:

    crop_size = round(train_crop_size · fx / train_fx)

(e.g. 48 px at fx = 262.5 for a 320×240 camera, 192 px at fx = 1050 for 1280×960); the window is then
area-resampled to 32×32 as at training time. The grasp stays in the user's pixel coordinates, so no mapping
back is needed. The integer rounding changes the metric window by at most 0.5 / crop_size (≤ 1 % for
fx ≥ 262.5 px). Pixels must be nearly square (|fx / fy − 1| ≤ ``max_pixel_aspect_error``), and fx must give
a window of at least the network's 32 px input (fx ≥ 175 px for the defaults). At fx = train_fx the quality
function is exactly ``QualityModel.predict``. The crop is not scaled with the depth: the network takes the
gripper depth z as its second input, as in Dex-Net, and its training depths are 0.65–0.75 m camera distance.
"""

from __future__ import annotations

import dataclasses
import functools
import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from rtg.detect.discovery import DiscoveryConfig, GrabCutDiscovery
from rtg.detect.query import Query, select
from rtg.detect.types import Detection
from rtg.errors import ConfigError, DetectionError, DetectionFailed, InputError, SearchError
from rtg.grasp.geometry import check_intrinsics, image_grasp_to_pose
from rtg.grasp.types import PANDA_MAX_WIDTH, GripperPose, ImageGrasp

__all__ = ["PlanConfig", "PlanResult", "plan", "plan_files", "make_quality_fn", "crop_size_for", "SEARCH_METHODS"]

SEARCH_METHODS = ("ucb", "ei", "random", "cem")


@dataclass(frozen=True)
class PlanConfig:
    """Settings of :func:`plan` beyond the search method and budget.

    Attributes:
        gripper_width: jaw opening of the gripper the network was trained for, metres (stored in the pose
            and used for the drawn jaw line).
        train_fx: focal length of the network's training camera, pixels.
        train_crop_size: side of the network's full-resolution training crop, pixels (Dex-Net: 96).
        max_pixel_aspect_error: largest accepted |fx / fy − 1| (the crop is scaled by fx).
        discovery: settings of :class:`rtg.detect.GrabCutDiscovery` (None: its defaults).
        grasp_search: settings of :func:`rtg.bo_search.plan_grasp` (None: its defaults).
    """

    gripper_width: float = PANDA_MAX_WIDTH
    train_fx: float = 525.0
    train_crop_size: int = 96
    max_pixel_aspect_error: float = 0.05
    discovery: DiscoveryConfig | None = None
    grasp_search: Any = None

    def __post_init__(self) -> None:
        if not (isinstance(self.gripper_width, (int, float)) and 0 < self.gripper_width <= PANDA_MAX_WIDTH):
            raise ConfigError(f"PlanConfig.gripper_width: expected in (0, {PANDA_MAX_WIDTH}] m, found "
                              f"{self.gripper_width!r}")
        if not (isinstance(self.train_fx, (int, float)) and np.isfinite(self.train_fx) and self.train_fx > 0):
            raise ConfigError(f"PlanConfig.train_fx: expected a positive focal length in pixels, found "
                              f"{self.train_fx!r}")
        if not (isinstance(self.train_crop_size, int) and not isinstance(self.train_crop_size, bool)
                and self.train_crop_size >= 2):
            raise ConfigError(f"PlanConfig.train_crop_size: expected an int >= 2 pixels, found "
                              f"{self.train_crop_size!r}")
        if not (isinstance(self.max_pixel_aspect_error, (int, float)) and 0 <= self.max_pixel_aspect_error < 1):
            raise ConfigError(f"PlanConfig.max_pixel_aspect_error: expected in [0, 1), found "
                              f"{self.max_pixel_aspect_error!r}")
        if self.discovery is not None and not isinstance(self.discovery, DiscoveryConfig):
            raise ConfigError(f"PlanConfig.discovery: expected None or a DiscoveryConfig, found "
                              f"{type(self.discovery).__name__}")
        if self.grasp_search is not None:
            from rtg.bo_search.grasp_search import GraspSearchConfig

            if not isinstance(self.grasp_search, GraspSearchConfig):
                raise ConfigError(f"PlanConfig.grasp_search: expected None or a GraspSearchConfig, found "
                                  f"{type(self.grasp_search).__name__}")


@dataclass(frozen=True, eq=False)
class PlanResult:
    """What :func:`plan` found.

    Attributes:
        grasp: the best image grasp (u px column, v px row, z m along the optical axis, θ rad in
            [−π/2, π/2)), in the input image's pixels; None when there is no grasp.
        quality: the GQ-CNN's success probability of ``grasp`` in [0, 1]; None without a grasp.
        pose_camera: the 6-D Panda TCP pose of ``grasp`` in the camera frame (OpenCV axes, metres; +z
            approach along the optical axis, +y jaw axis), width = the gripper opening; None without a grasp.
        detection: the selected target (mask, bbox, area_px, ...); None when no object was selected.
        detections: every object discovered, left to right.
        timings: seconds per stage: ``load`` (files only), ``validate``, ``model``, ``discover``, ``select``,
            ``search``, ``pose``, ``total`` (the sum of the stages run).
        reason: why there is no grasp (None when there is one).
        K: (3, 3) float64 intrinsics used, pixels.
        crop_size: full-resolution crop side used for the network, pixels (see the module docstring).
        jaw_width_px: the jaw opening at the grasp depth in pixels (``gripper_width · fx / z``); None
            without a grasp.
        search: the :class:`rtg.bo_search.GraspPlan` (every grasp tried); None when the search did not run.
        query: the query's description.
    """

    grasp: ImageGrasp | None
    quality: float | None
    pose_camera: GripperPose | None
    detection: Detection | None
    detections: list[Detection]
    timings: dict[str, float]
    reason: str | None
    K: np.ndarray
    crop_size: int
    jaw_width_px: float | None = None
    search: Any = None
    query: str = ""

    @property
    def ok(self) -> bool:
        """Whether a grasp was found."""
        return self.grasp is not None

    def to_dict(self) -> dict[str, Any]:
        """The JSON document of ``rtg plan --json``.

        Keys: ``grasp`` {``u``, ``v``, ``z``, ``theta``, ``quality``} (or null), ``pose_camera``
        {``position`` (3,) m, ``quaternion`` (4,) xyzw} (or null), ``detection`` {``bbox`` [x0, y0, x1, y1]
        (x1, y1 exclusive), ``area_px``} (or null), ``timings`` {stage: seconds}, and ``reason`` when there
        is no grasp.
        """
        out: dict[str, Any] = {
            "grasp": None,
            "pose_camera": None,
            "detection": None,
            "timings": {k: float(v) for k, v in self.timings.items()},
        }
        if self.grasp is not None and self.pose_camera is not None and self.quality is not None:
            g = self.grasp
            out["grasp"] = {"u": g.u, "v": g.v, "z": g.z, "theta": g.theta, "quality": float(self.quality)}
            out["pose_camera"] = {"position": [float(x) for x in self.pose_camera.position],
                                  "quaternion": [float(x) for x in self.pose_camera.quaternion]}
        if self.detection is not None:
            out["detection"] = {"bbox": [int(x) for x in self.detection.bbox], "area_px": int(self.detection.area_px)}
        if self.reason is not None:
            out["reason"] = self.reason
        return out


def crop_size_for(K: np.ndarray, config: PlanConfig | None = None, *, out_size: int = 32) -> int:
    """The full-resolution crop side for a camera, so the crop covers the training camera's metric window.

    Args:
        K: (3, 3) intrinsics, pixels.
        config: :class:`PlanConfig` (training camera and crop size).
        out_size: the network's input side, pixels; the crop must be at least this large.

    Returns:
        ``round(train_crop_size · fx / train_fx)`` pixels.

    Raises:
        InputError: pixels too far from square, or a focal length too small for the network's input.
    """
    cfg = config or PlanConfig()
    K = check_intrinsics(K)
    fx, fy = float(K[0, 0]), float(K[1, 1])
    if abs(fx / fy - 1.0) > cfg.max_pixel_aspect_error:
        raise InputError(f"intrinsics: expected nearly square pixels (|fx/fy - 1| <= {cfg.max_pixel_aspect_error}), "
                         f"found fx={fx:g}, fy={fy:g}")
    size = int(round(cfg.train_crop_size * fx / cfg.train_fx))
    if size < out_size:
        min_fx = cfg.train_fx * (out_size - 0.5) / cfg.train_crop_size
        raise InputError(f"intrinsics: fx={fx:g} px gives a {size} px crop, smaller than the network's "
                         f"{out_size} px input; expected fx >= {min_fx:.0f} px")
    return size


def make_quality_fn(model: Any, depth: np.ndarray, crop_size: int) -> Any:
    """The batched GQ-CNN quality function on one depth image, with a camera-scaled crop.

    Args:
        model: a :class:`rtg.grasp_net.QualityModel`.
        depth: (H, W) float32 metres; holes (NaN, ≤ 0) are filled from the nearest valid pixel once here.
        crop_size: full-resolution crop side, pixels (:func:`crop_size_for`).

    Returns:
        ``f(grasps (N, 4) [u, v, z, θ]) -> (N,) float64`` success probabilities; equal to
        ``model.predict(depth, grasps)`` when ``crop_size`` is the training crop (96).
    """
    from rtg.grasp.crop import extract_crops, fill_depth_holes

    filled = fill_depth_holes(depth)
    out_size = int(model.image_size)

    def quality(grasps: np.ndarray) -> np.ndarray:
        grasps = np.asarray(grasps, dtype=np.float64)
        if len(grasps) == 0:
            return np.zeros(0)
        crops = extract_crops(filled, grasps, crop_size=crop_size, out_size=out_size)
        return model.predict_crops(crops, grasps[:, 2])

    return quality


@functools.lru_cache(maxsize=4)
def _load_model_cached(path: str, mtime: float) -> Any:
    from rtg.grasp_net.quality import QualityModel

    return QualityModel.load(path)


def _resolve_model(model: Any) -> Any:
    """A QualityModel from None (shipped), a path, or a model; loads of the same file are cached."""
    if model is not None and not isinstance(model, (str, os.PathLike)):
        if not (hasattr(model, "predict_crops") and hasattr(model, "image_size")):
            raise ConfigError(f"model: expected None, a checkpoint path or a QualityModel, found "
                              f"{type(model).__name__}")
        return model
    if model is None:
        from rtg.grasp_net.quality import SHIPPED_CHECKPOINT
        from rtg.paths import data_path

        model = data_path(*SHIPPED_CHECKPOINT)
    p = Path(model)
    if p.is_dir():
        p = p / "model_final.pt"
    mtime = p.stat().st_mtime if p.is_file() else -1.0
    return _load_model_cached(str(p.resolve() if p.exists() else p), mtime)


def _as_generator(rng: np.random.Generator | int | None) -> np.random.Generator:
    if isinstance(rng, np.random.Generator):
        return rng
    if rng is None:
        return np.random.default_rng(0)
    if isinstance(rng, (int, np.integer)) and not isinstance(rng, bool) and rng >= 0:
        return np.random.default_rng(int(rng))
    raise ConfigError(f"rng: expected a numpy Generator or an int seed >= 0, found {rng!r}")


def _check_depth(depth: object) -> np.ndarray:
    if not isinstance(depth, np.ndarray):
        raise InputError(f"depth: expected an (H, W) float numpy array in metres, found {type(depth).__name__}")
    if depth.ndim == 3 and depth.shape[2] == 1:
        depth = depth[..., 0]
    if depth.ndim != 2 or depth.shape[0] < 8 or depth.shape[1] < 8:
        raise InputError(f"depth: expected shape (H, W) with H, W >= 8, found {depth.shape}")
    if not np.issubdtype(depth.dtype, np.floating):
        raise InputError(f"depth: expected a float array in metres, found dtype {depth.dtype} (a millimetre image? "
                         "divide by 1000 or use rtg.planning.load_depth)")
    out = depth.astype(np.float32, copy=True)
    with np.errstate(invalid="ignore"):
        out[~(np.isfinite(out) & (out > 0))] = np.nan
    return out


def _check_color(color: object, shape: tuple[int, int]) -> np.ndarray | None:
    if color is None:
        return None
    if not isinstance(color, np.ndarray) or color.ndim != 3 or color.shape[2] not in (3, 4):
        found = color.shape if isinstance(color, np.ndarray) else type(color).__name__
        raise InputError(f"color: expected an (H, W, 3) uint8 RGB image, found {found}")
    if color.shape[:2] != shape:
        raise InputError(f"color: expected the depth image's size {shape[1]}x{shape[0]} (WxH), found "
                         f"{color.shape[1]}x{color.shape[0]}")
    color = color[..., :3]
    if color.dtype != np.uint8:
        if np.issubdtype(color.dtype, np.floating) and np.nanmax(color) <= 1.0:
            color = np.clip(np.nan_to_num(color) * 255.0 + 0.5, 0, 255)
        color = np.clip(color, 0, 255).astype(np.uint8)
    return np.ascontiguousarray(color)


def plan(
    depth: np.ndarray,
    K: np.ndarray,
    color: np.ndarray | None = None,
    *,
    query: Query | None = None,
    search: str = "ucb",
    budget: int = 50,
    model: Any = None,
    rng: np.random.Generator | int | None = 0,
    config: PlanConfig | None = None,
    **search_kwargs: Any,
) -> PlanResult:
    """Plan a parallel-jaw grasp on a depth image from any pinhole camera.

    Steps: validate the inputs; discover the objects (:class:`rtg.detect.GrabCutDiscovery`, depth-only when
    ``color`` is None); select the queried one (:func:`rtg.detect.select`, default the largest); search
    the grasp maximising the GQ-CNN's quality inside its mask (:func:`rtg.bo_search.plan_grasp`), with the
    crop scaled to the camera's focal length (module docstring); convert it to the 6-D gripper pose in the
    camera frame (:func:`rtg.grasp.image_grasp_to_pose`).

    Args:
        depth: (H, W) float depth along the optical axis, metres; 0 / NaN / inf mark missing pixels.
        K: (3, 3) intrinsics of the depth image, pixels; the principal point must lie inside the image.
        color: (H, W, 3) uint8 RGB registered to ``depth``, or None (depth-only camera).
        query: which object (:class:`rtg.detect.Query`); None: the largest.
        search: ``"ucb"`` | ``"ei"`` | ``"random"`` | ``"cem"``.
        budget: grasps tried by the search.
        model: a :class:`rtg.grasp_net.QualityModel`, a checkpoint path, or None for the shipped checkpoint.
        rng: generator or int seed for discovery and search; same seed, same result.
        config: :class:`PlanConfig`.
        **search_kwargs: passed to the search method (e.g. ``beta=``).

    Returns:
        :class:`PlanResult`; ``grasp`` is None and ``reason`` says why when the depth has no valid pixel,
        the table cannot be found, no object is detected or matches the query, or no grasp inside the
        mask could be evaluated.

    Raises:
        InputError: wrong array types/shapes, intrinsics that do not fit the image, a focal length the
            crop cannot be scaled to.
        ConfigError: unknown search method, bad budget, query or config.
        AssetError / CheckpointError: the model cannot be loaded.
    """
    t_start = time.perf_counter()
    timings: dict[str, float] = {}
    cfg = config if config is not None else PlanConfig()
    if not isinstance(cfg, PlanConfig):
        raise ConfigError(f"config: expected a PlanConfig, found {type(cfg).__name__}")
    if search not in SEARCH_METHODS:
        raise ConfigError(f"search: expected one of {', '.join(SEARCH_METHODS)}, found {search!r}")
    if not (isinstance(budget, (int, np.integer)) and not isinstance(budget, bool) and budget >= 1):
        raise ConfigError(f"budget: expected an int >= 1, found {budget!r}")
    if query is not None and not isinstance(query, Query):
        raise ConfigError(f"query: expected None or a rtg.detect.Query, found {type(query).__name__}")
    q = query if query is not None else Query()
    gen = _as_generator(rng)
    depth = _check_depth(depth)
    from rtg.planning.io import check_intrinsics_for_image

    K = check_intrinsics_for_image(check_intrinsics(K), depth.shape, "depth image")
    color = _check_color(color, depth.shape)
    t = time.perf_counter()
    timings["validate"] = t - t_start

    qm = _resolve_model(model)
    crop_size = crop_size_for(K, cfg, out_size=int(qm.image_size))
    timings["model"] = time.perf_counter() - t

    def finish(reason: str | None, *, detections: list[Detection] | None = None, target: Detection | None = None,
               grasp: ImageGrasp | None = None, quality: float | None = None, pose: GripperPose | None = None,
               jaw_px: float | None = None, gp: Any = None) -> PlanResult:
        timings["total"] = sum(v for k, v in timings.items() if k != "total")
        return PlanResult(grasp=grasp, quality=quality, pose_camera=pose, detection=target,
                          detections=list(detections or []), timings=dict(timings), reason=reason, K=K,
                          crop_size=crop_size, jaw_width_px=jaw_px, search=gp, query=q.describe())

    n_valid = int(np.isfinite(depth).sum())
    if n_valid == 0:
        return finish("no grasp: the depth image has no valid pixel (all zero / NaN)")

    t = time.perf_counter()
    try:
        dets = GrabCutDiscovery(cfg.discovery).discover(color, depth, K, rng=gen)
    except DetectionError as exc:
        timings["discover"] = time.perf_counter() - t
        return finish(f"no grasp: object discovery failed: {exc}")
    timings["discover"] = time.perf_counter() - t

    t = time.perf_counter()
    try:
        target = select(dets, q, K=K)
    except DetectionFailed as exc:
        timings["select"] = time.perf_counter() - t
        return finish(f"no grasp: {exc}", detections=dets)
    timings["select"] = time.perf_counter() - t

    from rtg.bo_search.grasp_search import plan_grasp

    t = time.perf_counter()
    quality_fn = make_quality_fn(qm, depth, crop_size)
    try:
        gp = plan_grasp(depth, target.mask, quality_fn, method=search, budget=int(budget), rng=gen, K=K,
                        config=cfg.grasp_search, **search_kwargs)
    except SearchError as exc:
        timings["search"] = time.perf_counter() - t
        return finish(f"no grasp: no grasp inside the target's mask could be evaluated: {exc}",
                      detections=dets, target=target)
    timings["search"] = time.perf_counter() - t

    t = time.perf_counter()
    u, v, z, theta = (float(x) for x in gp.grasp)
    grasp = ImageGrasp(u=u, v=v, z=z, theta=theta)
    pose = image_grasp_to_pose(grasp, K, None, width=cfg.gripper_width)
    jaw_px = float(cfg.gripper_width * K[0, 0] / z)
    timings["pose"] = time.perf_counter() - t
    return finish(None, detections=dets, target=target, grasp=grasp, quality=float(gp.quality), pose=pose,
                  jaw_px=jaw_px, gp=gp)


@dataclass(frozen=True, eq=False)
class LoadedImages:
    """Images and intrinsics read by :func:`load_inputs`.

    Attributes:
        depth: (H, W) float32 metres, NaN where missing.
        color: (H, W, 3) uint8 RGB or None.
        K: (3, 3) float64 intrinsics checked against the depth image's size.
        seconds: time spent reading.
    """

    depth: np.ndarray
    color: np.ndarray | None
    K: np.ndarray
    seconds: float = field(default=0.0)


def load_inputs(depth_path: str | os.PathLike[str], intrinsics: str | os.PathLike[str],
                color_path: str | os.PathLike[str] | None = None, *, depth_scale: float = 0.001) -> LoadedImages:
    """Read the depth image, optional colour image and intrinsics, and check them against each other.

    Raises:
        InputError: unreadable files, sizes that do not match, intrinsics of another image size.
    """
    from rtg.planning.io import check_intrinsics_for_image, load_color, load_depth, load_intrinsics

    t = time.perf_counter()
    depth = load_depth(depth_path, depth_scale=depth_scale)
    intr = load_intrinsics(intrinsics)
    K = check_intrinsics_for_image(intr, depth.shape, f"depth image {depth_path}")
    color = None if color_path is None else load_color(color_path, depth.shape)
    return LoadedImages(depth, color, K, time.perf_counter() - t)


def plan_files(depth_path: str | os.PathLike[str], intrinsics: str | os.PathLike[str],
               color_path: str | os.PathLike[str] | None = None, *, depth_scale: float = 0.001,
               **kwargs: Any) -> tuple[PlanResult, LoadedImages]:
    """:func:`plan` on files (what ``rtg plan`` runs); ``timings["load"]`` holds the reading time.

    Args:
        depth_path: ``.npy`` metres or 16-bit PNG (units of ``depth_scale``).
        intrinsics: JSON / ``.intr`` file or ``"fx,fy,cx,cy"``.
        color_path: colour image or None.
        depth_scale: metres per unit of an integer depth image.
        **kwargs: passed to :func:`plan` (query, search, budget, model, rng, config).

    Returns:
        The plan (timings include ``load``, and ``total`` counts it) and the loaded inputs.
    """
    images = load_inputs(depth_path, intrinsics, color_path, depth_scale=depth_scale)
    res = plan(images.depth, images.K, images.color, **kwargs)
    timings = {"load": images.seconds, **res.timings}
    timings["total"] = res.timings["total"] + images.seconds
    return dataclasses.replace(res, timings=timings), images
