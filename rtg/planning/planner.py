"""The planner: the one path from an RGB-D image to a 6-D grasp — discover → select → score → search → pose.

```python
from rtg.detect import Query
from rtg.planning import Planner, PlannerConfig

planner = Planner(PlannerConfig(search="ucb", budget=50))   # holds the GQ-CNN (loaded on first use)
result = planner.plan(depth, K, color=rgb, query=Query.parse("color=red"), rng=0)
if result.ok:
    result.grasp            # ImageGrasp (u, v, z, θ)
    result.pose_camera      # GripperPose in the camera frame (approach along the optical axis)
else:
    result.reason           # why there is no grasp (empty table, no match, no valid depth, ...)
```

:meth:`Planner.locate` is the first half (discover + select) for callers that choose the grasp themselves (the
gymnasium environment). :func:`rtg.pipeline.run_episode`, ``rtg/ReachToGrasp-v0``, :func:`rtg.planning.plan`
and ``rtg plan`` all go through this class. How the network's crop follows other cameras is described in
:mod:`rtg.planning.scoring`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from rtg.bo_search.grasp_search import SEARCH_METHODS, GraspSearchConfig, plan_grasp
from rtg.camera import backproject_pixels, check_depth, check_intrinsics, check_intrinsics_for_image
from rtg.detect.discovery import DiscoveryConfig, GrabCutDiscovery
from rtg.detect.geometry import Plane
from rtg.detect.query import Query, select
from rtg.detect.table import TableEstimate
from rtg.detect.types import Detection
from rtg.errors import ConfigError, DetectionError, DetectionFailed, GraspError, InputError, SearchError
from rtg.grasp.geometry import image_grasp_to_pose, pose_to_image_grasp
from rtg.grasp.types import PANDA_MAX_WIDTH, GripperPose, ImageGrasp
from rtg.planning.problem import Located, SearchProblem
from rtg.planning.scoring import crop_size_for, resolve_model
from rtg.planning.virtual_view import VirtualView, top_down_view, view_tilt_deg
from rtg.rng import as_generator

__all__ = ["PlannerConfig", "Planner", "PlanResult", "Located", "SearchProblem", "VIEWS"]

#: Where :class:`Planner` may search the grasp (:attr:`PlannerConfig.view`).
VIEWS = ("auto", "camera", "top_down")


@dataclass(frozen=True)
class PlannerConfig:
    """Settings of :class:`Planner`.

    Attributes:
        search: grasp search method, one of :data:`rtg.bo_search.SEARCH_METHODS` (``ucb`` GP-UCB, ``ei``
            expected improvement, ``random`` Monte-Carlo, ``cem`` cross-entropy).
        budget: grasps tried by the search (quality evaluations plus rejected points outside the mask).
        model: GQ-CNN checkpoint file or training run folder; None: the shipped checkpoint.
        gripper_width: jaw opening of the gripper the network was trained for, metres (stored in the pose
            and used for the drawn jaw line).
        train_fx: focal length of the network's training camera, pixels.
        train_crop_size: side of the network's full-resolution training crop, pixels (Dex-Net: 96).
        max_pixel_aspect_error: largest accepted |fx / fy − 1| (the crop is scaled by fx).
        view: where the grasp is searched: ``"auto"`` (the camera's own image when it looks at the table
            within ``max_camera_tilt_deg`` of the table's normal from a height in ``camera_height_range``, else
            a virtual top-down view), ``"camera"``
            (always the camera's image) or ``"top_down"`` (always the virtual view; :mod:`rtg.planning.virtual_view`).
        max_camera_tilt_deg: the largest angle between the optical axis and the table's normal, degrees, at which
            ``view="auto"`` plans in the camera's own image (the network's training views lie within 20°).
        camera_height_range: (min, max) height of the camera above the table, metres, at which ``view="auto"``
            plans in the camera's own image (the training cameras stand 0.61–0.75 m above the table: a crop
            from farther away shows the object smaller, and its depths lie outside the training range).
        virtual_distance: height of the virtual top-down camera above the table, metres (the training camera's
            distance).
        discovery: settings of :class:`rtg.detect.GrabCutDiscovery`.
        grasp_search: settings of :func:`rtg.bo_search.plan_grasp`.
        torch_threads: torch CPU threads while the search scores its few grasps at a time (the process's
            setting is restored after each call); one is fastest, and far faster on a busy machine.
    """

    search: str = "ucb"
    budget: int = 50
    model: str | None = None
    gripper_width: float = PANDA_MAX_WIDTH
    train_fx: float = 525.0
    train_crop_size: int = 96
    max_pixel_aspect_error: float = 0.05
    view: str = "auto"
    max_camera_tilt_deg: float = 25.0
    camera_height_range: tuple[float, float] = (0.6, 0.8)
    virtual_distance: float = 0.70
    discovery: DiscoveryConfig = DiscoveryConfig()
    grasp_search: GraspSearchConfig = GraspSearchConfig()
    torch_threads: int = 1

    def __post_init__(self) -> None:
        if self.search not in SEARCH_METHODS:
            raise ConfigError(f"PlannerConfig.search: expected one of {', '.join(SEARCH_METHODS)}, found "
                              f"{self.search!r}")
        if not (isinstance(self.budget, (int, np.integer)) and not isinstance(self.budget, bool) and self.budget >= 1):
            raise ConfigError(f"PlannerConfig.budget: expected an int >= 1, found {self.budget!r}")
        if self.model is not None and not isinstance(self.model, str):
            raise ConfigError(f"PlannerConfig.model: expected None or a checkpoint path string, found "
                              f"{type(self.model).__name__}")
        if not (isinstance(self.gripper_width, (int, float)) and 0 < self.gripper_width <= PANDA_MAX_WIDTH):
            raise ConfigError(f"PlannerConfig.gripper_width: expected in (0, {PANDA_MAX_WIDTH}] m, found "
                              f"{self.gripper_width!r}")
        if not (isinstance(self.train_fx, (int, float)) and np.isfinite(self.train_fx) and self.train_fx > 0):
            raise ConfigError(f"PlannerConfig.train_fx: expected a positive focal length in pixels, found "
                              f"{self.train_fx!r}")
        if not (isinstance(self.train_crop_size, int) and not isinstance(self.train_crop_size, bool)
                and self.train_crop_size >= 2):
            raise ConfigError(f"PlannerConfig.train_crop_size: expected an int >= 2 pixels, found "
                              f"{self.train_crop_size!r}")
        if not (isinstance(self.max_pixel_aspect_error, (int, float)) and 0 <= self.max_pixel_aspect_error < 1):
            raise ConfigError(f"PlannerConfig.max_pixel_aspect_error: expected in [0, 1), found "
                              f"{self.max_pixel_aspect_error!r}")
        if self.view not in VIEWS:
            raise ConfigError(f"PlannerConfig.view: expected one of {', '.join(VIEWS)}, found {self.view!r}")
        if not (isinstance(self.max_camera_tilt_deg, (int, float)) and 0 <= self.max_camera_tilt_deg < 90):
            raise ConfigError(f"PlannerConfig.max_camera_tilt_deg: expected in [0, 90) degrees, found "
                              f"{self.max_camera_tilt_deg!r}")
        lo, hi = (float(x) for x in self.camera_height_range)
        if not 0 <= lo < hi:
            raise ConfigError(f"PlannerConfig.camera_height_range: expected 0 <= min < max metres, found "
                              f"{self.camera_height_range!r}")
        if not (isinstance(self.virtual_distance, (int, float)) and 0.1 <= self.virtual_distance <= 3.0):
            raise ConfigError(f"PlannerConfig.virtual_distance: expected in [0.1, 3] m, found "
                              f"{self.virtual_distance!r}")
        if not isinstance(self.discovery, DiscoveryConfig):
            raise ConfigError(f"PlannerConfig.discovery: expected a DiscoveryConfig, found "
                              f"{type(self.discovery).__name__}")
        if not (isinstance(self.torch_threads, (int, np.integer)) and not isinstance(self.torch_threads, bool)
                and self.torch_threads >= 1):
            raise ConfigError(f"PlannerConfig.torch_threads: expected an int >= 1, found {self.torch_threads!r}")
        if not isinstance(self.grasp_search, GraspSearchConfig):
            raise ConfigError(f"PlannerConfig.grasp_search: expected a GraspSearchConfig, found "
                              f"{type(self.grasp_search).__name__}")


@dataclass(frozen=True, eq=False)
class PlanResult:
    """What :meth:`Planner.plan` found.

    Attributes:
        grasp: the best image grasp (u px column, v px row, z m along the optical axis, θ rad in
            [−π/2, π/2)), in the input image's pixels; None when there is no grasp. In a top-down view it is
            the projection of the 6-D grasp into the input image (its approach is then ``pose_camera``'s +z,
            not the optical axis).
        quality: the GQ-CNN's success probability of ``grasp`` in [0, 1]; None without a grasp.
        pose_camera: the 6-D Panda TCP pose of ``grasp`` in the camera frame (OpenCV axes, metres; +z
            approach along the optical axis, +y jaw axis), width = the gripper opening; None without a grasp.
        detection: the selected target (mask, bbox, area_px, ...); None when no object was selected.
        detections: every object discovered, left to right.
        timings: seconds per stage: ``load`` (files only), ``validate``, ``model``, ``discover``, ``select``,
            ``view`` (top-down view only), ``search``, ``pose``, ``total`` (the sum of the stages run).
        reason: why there is no grasp (None when there is one).
        K: (3, 3) float64 intrinsics used, pixels.
        crop_size: full-resolution crop side used for the network, pixels (:mod:`rtg.planning.scoring`).
        jaw_width_px: the jaw opening at the grasp depth in pixels (``gripper_width · fx / z``); None
            without a grasp.
        search: the :class:`rtg.bo_search.GraspPlan` (every grasp tried, in the view's pixels); None when the
            search did not run.
        query: the query's description.
        view: where the grasp was searched: ``"camera"`` (the input image) or ``"top_down"`` (a virtual view
            looking down the table's normal, :mod:`rtg.planning.virtual_view`).
        camera_tilt_deg: angle between the optical axis and the table's normal, degrees (None without a table).
        view_grasp: the grasp in the view's own pixels (equal to ``grasp`` in the camera view).
        view_K: (3, 3) intrinsics of the view, pixels (``K`` in the camera view).
        T_camera_view: (4, 4) transform from the view's camera frame to the input camera's frame (identity in
            the camera view).
        table: the supporting table found by discovery (:class:`rtg.detect.TableEstimate`), or None.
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
    view: str = "camera"
    camera_tilt_deg: float | None = None
    view_grasp: ImageGrasp | None = None
    view_K: np.ndarray | None = None
    T_camera_view: np.ndarray | None = None
    table: TableEstimate | None = None

    @property
    def ok(self) -> bool:
        """Whether a grasp was found."""
        return self.grasp is not None

    @property
    def evaluations(self) -> int:
        """Grasps the network scored (those tried with their centre inside the search region)."""
        return 0 if self.search is None else int(np.sum(self.search.inside))

    def to_dict(self) -> dict[str, Any]:
        """The JSON document of ``rtg plan --json``.

        Keys: ``grasp`` {``u``, ``v``, ``z``, ``theta``, ``quality``} (or null), ``pose_camera``
        {``position`` (3,) m, ``quaternion`` (4,) xyzw} (or null), ``detection`` {``bbox`` [x0, y0, x1, y1]
        (x1, y1 exclusive), ``area_px``} (or null), ``view`` {``name`` ("camera" | "top_down"),
        ``camera_tilt_deg`` (or null)}, ``timings`` {stage: seconds}, and ``reason`` when there is no grasp.
        """
        out: dict[str, Any] = {
            "grasp": None,
            "pose_camera": None,
            "detection": None,
            "view": {"name": self.view,
                     "camera_tilt_deg": None if self.camera_tilt_deg is None else float(self.camera_tilt_deg)},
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


def _project_pose(pose: GripperPose, K: np.ndarray) -> ImageGrasp:
    """The image grasp that a camera-frame pose projects to (centre, depth, jaw-axis angle)."""
    try:
        u, v, z, theta = (float(x) for x in pose_to_image_grasp(pose, K))
    except GraspError:  # the jaw axis points along the viewing ray: no image angle
        p = np.asarray(pose.position, dtype=np.float64)
        u, v = float(K[0, 0] * p[0] / p[2] + K[0, 2]), float(K[1, 1] * p[1] / p[2] + K[1, 2])
        z, theta = float(p[2]), 0.0
    return ImageGrasp(u=u, v=v, z=z, theta=theta)


class Planner:
    """Discover → select → score → search → pose, on any pinhole camera's images.

    Args:
        config: :class:`PlannerConfig` (None: its defaults).
        model: a loaded :class:`rtg.grasp_net.QualityModel` to share between planners; None: load
            ``config.model`` (or the shipped checkpoint) on the first :meth:`plan`.
        discovery: a :class:`rtg.detect.GrabCutDiscovery`; None: one built from ``config.discovery``.

    Raises:
        ConfigError: a config or model of the wrong type.
    """

    def __init__(self, config: PlannerConfig | None = None, *, model: Any = None,
                 discovery: GrabCutDiscovery | None = None) -> None:
        cfg = config if config is not None else PlannerConfig()
        if not isinstance(cfg, PlannerConfig):
            raise ConfigError(f"config: expected a PlannerConfig, found {type(cfg).__name__}")
        if discovery is not None and not isinstance(discovery, GrabCutDiscovery):
            raise ConfigError(f"discovery: expected None or a GrabCutDiscovery, found {type(discovery).__name__}")
        self.config = cfg
        self._model = None if model is None else resolve_model(model)
        self.discovery = discovery if discovery is not None else GrabCutDiscovery(cfg.discovery)

    @property
    def model(self) -> Any:
        """The GQ-CNN (:class:`rtg.grasp_net.QualityModel`), loaded on first use."""
        if self._model is None:
            self._model = resolve_model(self.config.model)
        return self._model

    # ------------------------------------------------------------------ the two halves
    def locate(self, depth: np.ndarray, K: np.ndarray, color: np.ndarray | None = None, *,
               query: Query | None = None, rng: np.random.Generator | int | None = 0) -> Located:
        """Discover the objects and select the queried one.

        Args: as :meth:`plan`.

        Returns:
            :class:`Located`; ``target`` is None and ``reason`` says why when the depth has no valid pixel,
            the table cannot be found, or no detection matches the query.

        Raises:
            InputError: wrong array types/shapes, intrinsics that do not fit the image.
            ConfigError: a query or rng of the wrong type.
        """
        timings: dict[str, float] = {}
        t = time.perf_counter()
        q = self._check_query(query)
        gen = as_generator(rng, default_seed=0)
        depth, K, color = self._check_images(depth, K, color)
        timings["validate"] = time.perf_counter() - t
        return self._locate(depth, K, color, q, gen, timings)

    def plan(self, depth: np.ndarray, K: np.ndarray, color: np.ndarray | None = None, *,
             query: Query | None = None, rng: np.random.Generator | int | None = 0,
             region: np.ndarray | None = None, **search_kwargs: Any) -> PlanResult:
        """Plan a parallel-jaw grasp on a depth image.

        Steps: validate the inputs; discover the objects (depth-only when ``color`` is None); select the
        queried one (default the largest); search the grasp maximising the GQ-CNN's quality inside its mask
        (or inside ``region``), with the crop scaled to the camera's focal length; convert it to the 6-D
        gripper pose in the camera frame.

        Args:
            depth: (H, W) float depth along the optical axis, metres; 0 / NaN / inf mark missing pixels.
            K: (3, 3) intrinsics of the depth image, pixels; the principal point must lie inside the image.
            color: (H, W, 3) uint8 RGB registered to ``depth``, or None (depth-only camera).
            query: which object (:class:`rtg.detect.Query`, e.g. ``Query.parse("color=red")``); None: the largest.
            rng: generator or int seed for discovery and search; same seed, same result.
            region: (H, W) bool pixels to search instead of the target's mask (e.g. the whole table), or None.
            **search_kwargs: passed to the search method (e.g. ``beta=``).

        Returns:
            :class:`PlanResult`; ``grasp`` is None and ``reason`` says why when there is no target (see
            :meth:`locate`) or no grasp inside the mask could be evaluated.

        Raises:
            InputError: wrong array types/shapes, intrinsics that do not fit the image, a focal length the
                crop cannot be scaled to, a region of another shape.
            ConfigError: a bad query, rng or search option.
            AssetError / CheckpointError: the model cannot be loaded.
        """
        cfg = self.config
        timings: dict[str, float] = {}
        sp = self._prepare(depth, K, color, query, rng, region, timings)
        K, loc = sp.K, sp.located

        def finish(reason: str | None, *, grasp: ImageGrasp | None = None, quality: float | None = None,
                   pose: GripperPose | None = None, jaw_px: float | None = None, gp: Any = None,
                   view_grasp: ImageGrasp | None = None) -> PlanResult:
            timings.update({k: v for k, v in loc.timings.items() if k != "validate"})
            timings["total"] = sum(v for k, v in timings.items() if k != "total")
            return PlanResult(grasp=grasp, quality=quality, pose_camera=pose, detection=loc.target,
                              detections=list(loc.detections), timings=dict(timings),
                              reason=reason, K=K, crop_size=sp.camera_crop_size, jaw_width_px=jaw_px, search=gp,
                              query=sp.query, view_grasp=view_grasp, view_K=sp.view_K,
                              T_camera_view=sp.T_camera_view, view=sp.view, camera_tilt_deg=sp.camera_tilt_deg,
                              table=loc.table)

        if sp.reason is not None:
            return finish(sp.reason)
        t = time.perf_counter()
        quality_fn = sp.quality_fn()
        try:
            gp = plan_grasp(sp.depth, sp.mask, quality_fn, method=cfg.search, budget=int(cfg.budget), rng=sp.rng,
                            K=sp.view_K, config=cfg.grasp_search, **search_kwargs)
        except SearchError as exc:
            timings["search"] = time.perf_counter() - t
            return finish(f"no grasp: no grasp inside {sp.where} could be evaluated: {exc}")
        timings["search"] = time.perf_counter() - t

        t = time.perf_counter()
        u, v, z, theta = (float(x) for x in gp.grasp)
        view_grasp = ImageGrasp(u=u, v=v, z=z, theta=theta)
        pose = image_grasp_to_pose(view_grasp, sp.view_K, None, width=cfg.gripper_width)
        grasp = view_grasp
        if sp.view == "top_down":
            pose = pose.transformed(sp.T_camera_view, frame="camera")
            grasp = _project_pose(pose, K)
        jaw_px = float(cfg.gripper_width * K[0, 0] / grasp.z)
        timings["pose"] = time.perf_counter() - t
        return finish(None, grasp=grasp, quality=float(gp.quality), pose=pose, jaw_px=jaw_px, gp=gp,
                      view_grasp=view_grasp)

    def search_problem(self, depth: np.ndarray, K: np.ndarray, color: np.ndarray | None = None, *,
                       query: Query | None = None, rng: np.random.Generator | int | None = 0,
                       region: np.ndarray | None = None) -> SearchProblem:
        """What :meth:`plan` hands its grasp search, without searching: the first half of :meth:`plan` (validate,
        discover, select, choose the view) on the same path.

        Args: as :meth:`plan`.

        Returns:
            :class:`SearchProblem`; ``reason`` says why there is none (as :attr:`PlanResult.reason`).

        Raises:
            as :meth:`plan`.
        """
        return self._prepare(depth, K, color, query, rng, region, {})

    def _prepare(self, depth: Any, K: Any, color: Any, query: Query | None, rng: np.random.Generator | int | None,
                 region: np.ndarray | None, timings: dict[str, float]) -> SearchProblem:
        """Validate, discover, select and choose the view: :meth:`plan` up to its search (stage seconds into
        ``timings``: ``validate``, ``model``, ``view``)."""
        cfg = self.config
        t = time.perf_counter()
        q = self._check_query(query)
        gen = as_generator(rng, default_seed=0)
        depth, K, color = self._check_images(depth, K, color)
        if region is not None:
            region = np.asarray(region)
            if region.shape != depth.shape:
                raise InputError(f"region: expected the depth image's shape {depth.shape}, found {region.shape}")
            region = region.astype(bool)
        t1 = time.perf_counter()
        timings["validate"] = t1 - t

        qm = self.model
        crop_size = crop_size_for(K, train_fx=cfg.train_fx, train_crop_size=cfg.train_crop_size,
                                  max_pixel_aspect_error=cfg.max_pixel_aspect_error, out_size=int(qm.image_size))
        timings["model"] = time.perf_counter() - t1

        loc = self._locate(depth, K, color, q, gen, {})
        tilt = None if loc.plane is None else view_tilt_deg(loc.plane.normal)
        where = "the target's mask" if region is None else "the search region"
        common = dict(located=loc, K=K, camera_crop_size=crop_size, camera_tilt_deg=tilt, query=q.describe(),
                      rng=gen, where=where, model=qm, torch_threads=cfg.torch_threads)

        def problem(reason: str | None = None, **kw: Any) -> SearchProblem:
            base: dict[str, Any] = dict(depth=depth, mask=None, view_K=K, crop_size=crop_size, view="camera",
                                        T_camera_view=np.eye(4))
            return SearchProblem(reason=reason, **{**common, **base, **kw})

        if loc.target is None:
            return problem(f"no grasp: {loc.reason}")
        mask = loc.target.mask if region is None else region
        t = time.perf_counter()
        if cfg.view == "top_down" or (cfg.view == "auto" and loc.plane is not None and not self._camera_like_training(
                loc.plane, tilt)):
            if loc.plane is None:
                return problem("no grasp: a top-down view needs the table's plane, which was not found")
            vv = self._top_down(depth, K, loc)
            s_mask = vv.mask(mask)
            s_crop = crop_size_for(vv.K, train_fx=cfg.train_fx, train_crop_size=cfg.train_crop_size,
                                   max_pixel_aspect_error=cfg.max_pixel_aspect_error, out_size=int(qm.image_size))
            timings["view"] = time.perf_counter() - t
            top = dict(depth=vv.depth, mask=s_mask, view_K=vv.K, crop_size=s_crop, view="top_down",
                       T_camera_view=vv.T_camera_view)
            if not s_mask.any():
                return problem(f"no grasp: {where} has no pixel in the top-down view", **top)
            return problem(**top)
        return problem(mask=mask)

    def _camera_like_training(self, plane: Plane, tilt_deg: float) -> bool:
        """Whether the camera sees the table as the network's training cameras did (tilt and height)."""
        lo, hi = self.config.camera_height_range
        return tilt_deg <= self.config.max_camera_tilt_deg and lo <= abs(float(plane.offset)) <= hi

    def _top_down(self, depth: np.ndarray, K: np.ndarray, loc: Located) -> VirtualView:
        """The virtual top-down view centred on the target (:mod:`rtg.planning.virtual_view`)."""
        assert loc.plane is not None and loc.target is not None
        center = np.asarray(loc.target.centroid_cam, dtype=np.float64)
        if not np.all(np.isfinite(center)):  # no 3-D centroid: the mean of the target's valid points
            v, u = np.nonzero(loc.target.mask & np.isfinite(depth))
            center = backproject_pixels(np.column_stack([u, v]), depth[v, u], K).mean(axis=0)
        return top_down_view(depth, K, loc.plane.normal, loc.plane.offset, center,
                             distance=self.config.virtual_distance, focal=self.config.train_fx,
                             shape=(480, 640))

    # ------------------------------------------------------------------ internals
    @staticmethod
    def _check_query(query: Query | None) -> Query:
        if query is not None and not isinstance(query, Query):
            raise ConfigError(f"query: expected None or a rtg.detect.Query (Query.parse('color=red')), found "
                              f"{type(query).__name__}")
        return query if query is not None else Query()

    @staticmethod
    def _check_images(depth: object, K: object, color: object) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        d = check_depth(depth)
        Kc = check_intrinsics_for_image(check_intrinsics(K), d.shape, "depth image")
        return d, Kc, _check_color(color, d.shape)

    def _locate(self, depth: np.ndarray, K: np.ndarray, color: np.ndarray | None, q: Query,
                gen: np.random.Generator, timings: dict[str, float]) -> Located:
        found: list[Any] = [None]

        def done(reason: str | None, dets: list[Detection], target: Detection | None = None) -> Located:
            f = found[0]
            return Located(detections=list(dets), target=target, reason=reason, query=q.describe(),
                           timings=dict(timings), table=None if f is None else f.table)

        if not np.isfinite(depth).any():
            return done("the depth image has no valid pixel (all zero / NaN)", [])
        t = time.perf_counter()
        try:
            found[0] = self.discovery.run(color, depth, K, rng=gen)
            dets = found[0].detections
        except DetectionError as exc:
            timings["discover"] = time.perf_counter() - t
            return done(f"object discovery failed: {exc}", [])
        timings["discover"] = time.perf_counter() - t
        t = time.perf_counter()
        try:
            target = select(dets, q, K=K)
        except DetectionFailed as exc:
            timings["select"] = time.perf_counter() - t
            why = found[0].reason  # discovery's own answer: "no object on the table: ...", ...
            return done(f"{exc} ({why})" if not dets and why else str(exc), dets)
        timings["select"] = time.perf_counter() - t
        return done(None, dets, target)
