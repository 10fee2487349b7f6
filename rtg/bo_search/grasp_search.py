"""Grasp search inside a target's mask: the pipeline's use of the search methods.

The search runs over ``s = (u, v, δ, θ)``:

* ``u, v`` — centre pixel (column, row), continuous, inside the mask's bounding box;
* ``δ`` — gripper depth *below the local surface*, metres, in ``[depth_offset_min, depth_offset_max]``
  (Dex-Net: 0.5–5 cm below the surface); the image grasp's ``z = depth[v, u] + δ`` where ``depth[v, u]``
  is the depth at the nearest pixel. Searching the offset instead of an absolute z keeps every candidate at a
  sensible depth whatever the object's height, and z still spans the mask's depth range plus the offsets;
* ``θ`` — jaw-axis angle in ``[−π/2, π/2)``, periodic with period π (the GP treats it so).

Points outside the mask are *rejected* deliberately: the quality function is not called for them and they
score ``outside_value`` (default 0, the floor of a success probability). The GP therefore learns where the
mask is; the search cannot return a grasp centred off the object (the best grasp is always inside, unless
every evaluation was outside, which raises :class:`~rtg.errors.SearchError`).

``quality_fn`` is any batched callable ``(N, 4) -> (N,)`` on image grasps ``[u, v, z, θ]`` (for example
``functools.partial(model.predict, depth)`` of the GQ-CNN); this module does not import the network.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from rtg.bo_search.baselines import CEM, RandomSearch
from rtg.bo_search.gp_search import GPUCB, ExpectedImprovement
from rtg.bo_search.optimize import InnerConfig
from rtg.bo_search.search import Search, SearchResult
from rtg.errors import ConfigError, InputError, SearchError
from rtg.grasp.types import DEPTH_OFFSET_RANGE

__all__ = ["GraspSearchConfig", "GraspPlan", "GraspObjective", "plan_grasp", "grasp_bounds", "grasp_objective",
           "METHODS", "SEARCH_METHODS"]

#: The search-method registry: the one place that maps a method's name to its class.
METHODS: dict[str, type[Search]] = {"ucb": GPUCB, "ei": ExpectedImprovement, "random": RandomSearch, "cem": CEM}
#: The names of :data:`METHODS`, in order (GP-UCB first: the default).
SEARCH_METHODS: tuple[str, ...] = tuple(METHODS)


@dataclass(frozen=True)
class GraspSearchConfig:
    """Settings of :func:`plan_grasp`.

    Attributes:
        depth_offset_min: smallest gripper depth below the surface, metres.
        depth_offset_max: largest gripper depth below the surface, metres.
        outside_value: score of a grasp whose centre pixel is outside the mask (not passed to quality_fn).
        bbox_margin_px: pixels added around the mask's bounding box on each side (clipped to the image).
        batch_size: points per search round (q) after the initial design; the quality function sees one batch
            per round. The default 5 turns a budget of 50 into 10 calls of the quality function (the GQ-CNN's
            batched forward pass costs about as much for 5 crops as for 1) and 9 GP fits instead of 45; the
            batch is filled by the kriging believer.
        inner: the acquisition maximisation of the GP methods (:class:`~rtg.bo_search.optimize.InnerConfig`):
            here no DIRECT (its evaluations are one point at a time, which made it most of the search's time),
            512 random points scored in one batch, then 10 L-BFGS-B iterations from each of the best 3 of them
            and of the incumbents; ignored when ``inner=`` is passed to :func:`plan_grasp`. The joint polish
            (``InnerConfig(joint_polish=True, polish_maxiter=20)``) is faster but grasped fewer objects at a
            budget of 20 (``BENCHMARKS.md``, "Soak").
    """

    depth_offset_min: float = DEPTH_OFFSET_RANGE[0]
    depth_offset_max: float = DEPTH_OFFSET_RANGE[1]
    outside_value: float = 0.0
    bbox_margin_px: float = 0.0
    batch_size: int = 5
    inner: InnerConfig = InnerConfig(direct_maxfun=0, n_random=512, polish_maxiter=10)

    def __post_init__(self) -> None:
        if not 0 <= self.depth_offset_min < self.depth_offset_max:
            raise ConfigError(f"GraspSearchConfig.depth_offset_min/max: expected 0 <= min < max, found "
                              f"{self.depth_offset_min}, {self.depth_offset_max}")
        if not np.isfinite(self.outside_value):
            raise ConfigError(f"GraspSearchConfig.outside_value: expected a finite number, found {self.outside_value}")
        if not isinstance(self.inner, InnerConfig):
            raise ConfigError(f"GraspSearchConfig.inner: expected an InnerConfig, found {type(self.inner).__name__}")
        if self.bbox_margin_px < 0 or self.batch_size < 1:
            raise ConfigError(f"GraspSearchConfig: bbox_margin_px >= 0 and batch_size >= 1 expected, found "
                              f"{self.bbox_margin_px}, {self.batch_size}")


@dataclass(frozen=True, eq=False)
class GraspPlan:
    """The best image grasp found and the search that found it.

    Attributes:
        grasp: (4,) float64 image grasp ``[u px (column), v px (row), z m (depth along the optical axis), θ rad]``,
            θ in [−π/2, π/2).
        quality: ``quality_fn`` at ``grasp``.
        method: search method name.
        bounds: (4, 2) search bounds of ``(u, v, δ, θ)``.
        result: the :class:`SearchResult` over ``(u, v, δ, θ)`` (outside-mask points score ``outside_value``).
        grasps: (budget, 4) every image grasp tried ``[u, v, z, θ]`` (z = surface + δ).
        inside: (budget,) bool, whether each tried grasp's centre pixel was inside the mask.
    """

    grasp: np.ndarray
    quality: float
    method: str
    bounds: np.ndarray
    result: SearchResult
    grasps: np.ndarray
    inside: np.ndarray

    def to_image_grasp(self) -> object:
        """The grasp as ``rtg.grasp.ImageGrasp`` (imported lazily; needs the grasp package)."""
        from rtg.grasp import ImageGrasp  # type: ignore[attr-defined]

        u, v, z, t = (float(a) for a in self.grasp)
        return ImageGrasp(u=u, v=v, z=z, theta=t)


def _check_inputs(depth: np.ndarray, mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    depth = np.asarray(depth)
    mask = np.asarray(mask)
    if depth.ndim != 2:
        raise InputError(f"depth: expected shape (H, W), found {depth.shape}")
    if mask.shape != depth.shape:
        raise InputError(f"mask: expected the depth's shape {depth.shape}, found {mask.shape}")
    mask = mask.astype(bool) & np.isfinite(depth) & (depth > 0)
    if not mask.any():
        raise SearchError("mask: expected at least one pixel with a valid depth inside the mask, found none")
    return depth.astype(np.float64), mask


def grasp_bounds(depth: np.ndarray, mask: np.ndarray, config: GraspSearchConfig | None = None) -> np.ndarray:
    """Search bounds (4, 2) of ``(u, v, δ, θ)`` for a mask: pixel bbox (± 0.5 px, + margin, inside the image),
    offsets, [−π/2, π/2]."""
    cfg = config or GraspSearchConfig()
    depth, mask = _check_inputs(depth, mask)
    H, W = depth.shape
    rows, cols = np.nonzero(mask)
    m = cfg.bbox_margin_px
    # clipped to the pixel-centre range [0, W - 1] x [0, H - 1]: a grasp centre must lie inside the image
    u0, u1 = max(cols.min() - 0.5 - m, 0.0), min(cols.max() + 0.5 + m, W - 1.0)
    v0, v1 = max(rows.min() - 0.5 - m, 0.0), min(rows.max() + 0.5 + m, H - 1.0)
    return np.array([[u0, u1], [v0, v1], [cfg.depth_offset_min, cfg.depth_offset_max], [-np.pi / 2, np.pi / 2]])


@dataclass(frozen=True, eq=False)
class GraspObjective:
    """The landscape :func:`plan_grasp` searches: ``(u, v, δ, θ) -> quality``, outside-mask points at
    ``outside_value``; callable on ``(n, 4)`` search points, returning ``(n,)`` float64.

    Attributes:
        bounds: (4, 2) search bounds of ``(u, v, δ, θ)`` (:func:`grasp_bounds`).
        depth: (H, W) float64 depth, metres.
        mask: (H, W) bool, the mask's pixels with a valid depth.
        quality_fn: the batched quality function on image grasps ``[u, v, z, θ]``.
        outside_value: the score of a point whose centre pixel is outside the mask.
    """

    bounds: np.ndarray
    depth: np.ndarray
    mask: np.ndarray
    quality_fn: Callable[[np.ndarray], np.ndarray]
    outside_value: float

    def to_image(self, S: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(n, 4) search points -> image grasps (n, 4) ``[u, v, z = depth + δ, θ in [−π/2, π/2)]`` and
        inside-mask flags (n,)."""
        H, W = self.depth.shape
        ui = np.clip(np.rint(S[:, 0]).astype(np.int64), 0, W - 1)
        vi = np.clip(np.rint(S[:, 1]).astype(np.int64), 0, H - 1)
        inside = self.mask[vi, ui]
        G = S.copy()
        G[:, 2] = self.depth[vi, ui] + S[:, 2]
        G[:, 3] = np.mod(S[:, 3] + np.pi / 2, np.pi) - np.pi / 2  # θ in [−π/2, π/2)
        return G, inside

    def __call__(self, S: np.ndarray) -> np.ndarray:
        G, inside = self.to_image(S)
        out = np.full(S.shape[0], float(self.outside_value))
        if inside.any():
            q = np.asarray(self.quality_fn(G[inside]), dtype=np.float64)
            if q.shape != (int(inside.sum()),):
                raise SearchError(f"quality_fn: expected shape ({int(inside.sum())},) for grasps of shape "
                                  f"{G[inside].shape}, found {q.shape}")
            out[inside] = q
        return out


def grasp_objective(depth: np.ndarray, mask: np.ndarray, quality_fn: Callable[[np.ndarray], np.ndarray],
                    config: GraspSearchConfig | None = None) -> GraspObjective:
    """The objective and bounds :func:`plan_grasp` searches on a mask (the one place that builds them).

    Args:
        depth: (H, W) float, metres along the optical axis.
        mask: (H, W) bool (or 0/1), the target's pixels.
        quality_fn: batched ``(N, 4) float64 [u, v, z, θ] -> (N,)`` grasp quality.
        config: :class:`GraspSearchConfig` (bounds margin, depth offsets, outside value).

    Raises:
        InputError: depth/mask shapes; SearchError: no mask pixel with a valid depth.
    """
    cfg = config or GraspSearchConfig()
    depth, mask = _check_inputs(depth, mask)
    return GraspObjective(bounds=grasp_bounds(depth, mask, cfg), depth=depth, mask=mask, quality_fn=quality_fn,
                          outside_value=float(cfg.outside_value))


def plan_grasp(depth: np.ndarray, mask: np.ndarray, quality_fn: Callable[[np.ndarray], np.ndarray], *,
               method: str = "ucb", budget: int = 50, rng: np.random.Generator | int,
               K: np.ndarray | None = None, config: GraspSearchConfig | None = None,
               **search_kwargs: object) -> GraspPlan:
    """Search the best image grasp on the target's mask.

    Args:
        depth: (H, W) float, metres along the optical axis.
        mask: (H, W) bool (or 0/1), the target's pixels.
        quality_fn: batched ``(N, 4) float64 [u, v, z, θ] -> (N,)`` grasp quality (e.g. the GQ-CNN's
            ``predict`` bound to ``depth``); NaN marks a grasp that could not be evaluated.
        method: ``"ucb"`` | ``"ei"`` | ``"random"`` | ``"cem"``.
        budget: number of grasps tried (quality evaluations + rejected outside-mask points).
        rng: generator or int seed.
        K: (3, 3) intrinsics; not needed by the search itself (the grasp stays in image coordinates); accepted
            so that callers can pass the camera uniformly, and validated when given.
        config: :class:`GraspSearchConfig`.
        **search_kwargs: passed to the search class (e.g. ``beta=``, ``xi=``, ``n_init=``).

    Returns:
        :class:`GraspPlan`.

    Raises:
        InputError: depth/mask shapes; SearchError: empty mask, bad budget, or no evaluable grasp.
    """
    cfg = config or GraspSearchConfig()
    if method not in METHODS:
        raise ConfigError(f"method: expected one of {sorted(METHODS)}, found {method!r}")
    if K is not None and np.asarray(K).shape != (3, 3):
        raise InputError(f"K: expected shape (3, 3), found {np.asarray(K).shape}")
    obj = grasp_objective(depth, mask, quality_fn, cfg)
    bounds, objective, to_image = obj.bounds, obj, obj.to_image

    kwargs = dict(search_kwargs)
    if method != "cem":
        kwargs.setdefault("batch_size", cfg.batch_size)
    if method in ("ucb", "ei"):
        kwargs.setdefault("inner", cfg.inner)
    searcher = METHODS[method](bounds, budget, periodic={3: np.pi}, **kwargs)
    res = searcher.maximize(objective, rng)
    G, inside = to_image(res.X)
    score = np.where(inside & np.isfinite(res.y), res.y, -np.inf)
    if not np.isfinite(score).any():
        raise SearchError(f"plan_grasp: none of the {budget} grasps tried had its centre inside the mask with a "
                          f"finite quality; increase the budget or check the mask")
    ib = int(np.argmax(score))
    return GraspPlan(grasp=G[ib].copy(), quality=float(res.y[ib]), method=method, bounds=bounds, result=res,
                     grasps=G, inside=inside)
