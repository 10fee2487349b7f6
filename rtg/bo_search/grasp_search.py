"""Grasp search inside a target's mask: the pipeline's use of the search methods.

The search runs over ``s = (u, v, δ, θ)``:

* ``u, v`` — centre pixel (column, row), continuous, inside the mask's bounding box — or, for a mask that
  its principal axes enclose in a smaller box (a thin object lying diagonally), as offsets ``(a, b)`` in pixels
  along those axes from the mask's centroid, inside that box (:func:`search_frame`);
* ``δ`` — gripper depth *below the local surface*, metres, in ``[depth_offset_min, depth_offset_max]``
  (Dex-Net: 0.5–5 cm below the surface); the image grasp's ``z = depth[v, u] + δ`` where ``depth[v, u]``
  is the depth at the nearest pixel. Searching the offset instead of an absolute z keeps every candidate at a
  sensible depth whatever the object's height, and z still spans the mask's depth range plus the offsets;
* ``θ`` — jaw-axis angle in ``[−π/2, π/2)``, periodic with period π (the GP treats it so).

The initial design (and every batch of the random search) lies in the box, or, when not one of its centres
is on the mask, on the mask's pixels (:attr:`GraspSearchConfig.design`, :meth:`GraspObjective.design_map`).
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

__all__ = ["DESIGNS", "GraspSearchConfig", "GraspPlan", "GraspObjective", "SearchFrame", "plan_grasp", "grasp_bounds",
           "grasp_objective", "search_frame", "METHODS", "SEARCH_METHODS"]

#: The search-method registry: the one place that maps a method's name to its class.
METHODS: dict[str, type[Search]] = {"ucb": GPUCB, "ei": ExpectedImprovement, "random": RandomSearch, "cem": CEM}
#: The names of :data:`METHODS`, in order (GP-UCB first: the default).
SEARCH_METHODS: tuple[str, ...] = tuple(METHODS)
#: Where a design puts its grasp centres (:attr:`GraspSearchConfig.design`).
DESIGNS = ("when_missed", "mask", "box")


@dataclass(frozen=True)
class GraspSearchConfig:
    """Settings of :func:`plan_grasp`.

    Attributes:
        depth_offset_min: smallest gripper depth below the surface, metres.
        depth_offset_max: largest gripper depth below the surface, metres.
        outside_value: score of a grasp whose centre pixel is outside the mask (not passed to quality_fn).
        bbox_margin_px: pixels added around the mask's bounding box on each side (clipped to the image).
        oriented_box: search the centre over the box of the mask's principal axes when its area is smaller
            than the axis-aligned bounding box's (:func:`search_frame`). A thin object lying diagonally fills a
            few per cent of its axis-aligned box, and a search over that box can spend its whole budget off the
            mask; False: always the axis-aligned box.
        design: where the initial design (and every batch of a random search) puts its centres
            (:meth:`GraspObjective.design_map`): ``"when_missed"`` (default) uniformly in the box, unless not
            one of the batch's centres falls on the mask — then all of them go onto the mask's pixels;
            ``"mask"``: always on the mask's pixels; ``"box"``: always in the box (a ragged mask that fills a
            few per cent of it can then get no evaluated grasp at all). The rejected points of a design in the
            box tell the GP where the mask ends, which at small budgets matters: putting every design on the
            mask grasped 187 of the soak's 200 objects against 195 for the box and 196 for ``"when_missed"``
            (with the per-start L-BFGS-B polish; ``BENCHMARKS.md``, "Soak").
        batch_size: points per search round (q) after the initial design; the quality function sees one batch
            per round. The default 5 turns a budget of 50 into 10 calls of the quality function (the GQ-CNN's
            batched forward pass costs about as much for 5 crops as for 1) and 9 GP fits instead of 45; the
            batch is filled by the kriging believer.
        inner: the acquisition maximisation of the GP methods (:class:`~rtg.bo_search.optimize.InnerConfig`):
            here no DIRECT (its evaluations are one point at a time, which made it most of the search's time),
            512 random points scored in one batch, then at most 10 iterations of the batched projected Newton
            polish (``polish="newton"``) from the best 3 of them and of the incumbents at once; ignored when
            ``inner=`` is passed to :func:`plan_grasp`. On the 540 acquisitions of 12 plans it reached at least
            the value of 10 L-BFGS-B iterations from each start in 92 % of them, in half the time
            (``BENCHMARKS.md``, "Planning on a user's image").
        gp_n_init: the GP methods' initial design, grasps (ignored when ``n_init=`` is passed to
            :func:`plan_grasp`). One batch: the planner's episodes, soak and timings were measured with it; the
            library's default for 4 dimensions, 2 (d + 1) = 10, would spend a fifth of a budget of 50 on it.
    """

    depth_offset_min: float = DEPTH_OFFSET_RANGE[0]
    depth_offset_max: float = DEPTH_OFFSET_RANGE[1]
    outside_value: float = 0.0
    bbox_margin_px: float = 0.0
    oriented_box: bool = True
    design: str = "when_missed"
    batch_size: int = 5
    inner: InnerConfig = InnerConfig(direct_maxfun=0, n_random=512, polish_maxiter=10, polish="newton")
    gp_n_init: int = 5

    def __post_init__(self) -> None:
        if not 0 <= self.depth_offset_min < self.depth_offset_max:
            raise ConfigError(f"GraspSearchConfig.depth_offset_min/max: expected 0 <= min < max, found "
                              f"{self.depth_offset_min}, {self.depth_offset_max}")
        if not np.isfinite(self.outside_value):
            raise ConfigError(f"GraspSearchConfig.outside_value: expected a finite number, found {self.outside_value}")
        if not isinstance(self.inner, InnerConfig):
            raise ConfigError(f"GraspSearchConfig.inner: expected an InnerConfig, found {type(self.inner).__name__}")
        if self.design not in DESIGNS:
            raise ConfigError(f"GraspSearchConfig.design: expected one of {', '.join(DESIGNS)}, found "
                              f"{self.design!r}")
        if not isinstance(self.gp_n_init, (int, np.integer)) or self.gp_n_init < 0:
            raise ConfigError(f"GraspSearchConfig.gp_n_init: expected an integer >= 0, found {self.gp_n_init!r}")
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
        bounds: (4, 2) search bounds of the search point: ``(u, v, δ, θ)``, or ``(a, b, δ, θ)`` in an oriented
            frame (``frame``).
        result: the :class:`SearchResult` over the search points (outside-mask points score ``outside_value``).
        grasps: (budget, 4) every image grasp tried ``[u, v, z, θ]`` (z = surface + δ).
        inside: (budget,) bool, whether each tried grasp's centre pixel was inside the mask.
        frame: the :class:`SearchFrame` that maps a search point's first two coordinates to the centre pixel.
    """

    grasp: np.ndarray
    quality: float
    method: str
    bounds: np.ndarray
    result: SearchResult
    grasps: np.ndarray
    inside: np.ndarray
    frame: SearchFrame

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


@dataclass(frozen=True, eq=False)
class SearchFrame:
    """Where the search's first two coordinates put the grasp's centre: ``[u, v] = origin + [a, b] @ axes``.

    Attributes:
        origin: (2,) float64 pixel ``(u, v)`` of the frame's origin (0, 0 for the image frame).
        axes: (2, 2) float64, rows the unit axis directions of ``a`` and ``b`` in ``(u, v)`` pixels (the identity
            for the image frame).
        bounds: (2, 2) float64 ``[[a0, a1], [b0, b1]]`` pixels.
        oriented: whether the frame is the mask's principal axes (False: the image's own axes).
    """

    origin: np.ndarray
    axes: np.ndarray
    bounds: np.ndarray
    oriented: bool

    def to_pixels(self, AB: np.ndarray) -> np.ndarray:
        """(n, 2) search coordinates -> (n, 2) float64 pixel centres ``(u, v)``."""
        AB = np.asarray(AB, dtype=np.float64)
        if not self.oriented:
            return AB.copy()
        return self.origin + AB @ self.axes


def search_frame(mask: np.ndarray, config: GraspSearchConfig | None = None) -> SearchFrame:
    """The box the search draws grasp centres from, for a mask.

    The axis-aligned bounding box of the mask's pixels (± 0.5 px, + ``bbox_margin_px``, clipped to the image's
    pixel centres), unless ``config.oriented_box`` and the box along the mask's principal axes (the
    eigenvectors of its pixels' covariance, centred on their mean, ± 0.5 px + margin) has a smaller area; that
    box may reach past the image's edge, whose points are rejected as outside the mask.

    Args:
        mask: (H, W) bool, at least one pixel set.
        config: :class:`GraspSearchConfig`.
    """
    cfg = config or GraspSearchConfig()
    H, W = mask.shape
    rows, cols = np.nonzero(mask)
    m = cfg.bbox_margin_px
    # clipped to the pixel-centre range [0, W - 1] x [0, H - 1]: a grasp centre must lie inside the image
    u0, u1 = max(cols.min() - 0.5 - m, 0.0), min(cols.max() + 0.5 + m, W - 1.0)
    v0, v1 = max(rows.min() - 0.5 - m, 0.0), min(rows.max() + 0.5 + m, H - 1.0)
    image = SearchFrame(origin=np.zeros(2), axes=np.eye(2), bounds=np.array([[u0, u1], [v0, v1]]), oriented=False)
    if not cfg.oriented_box or rows.size < 3:
        return image
    P = np.column_stack([cols, rows]).astype(np.float64)
    origin = P.mean(axis=0)
    _, vecs = np.linalg.eigh(np.cov(P - origin, rowvar=False))
    axes = vecs[:, ::-1].T.copy()  # rows: major, then minor axis
    for k in range(2):  # a fixed sign: the larger |component| positive, so the same mask gives the same frame
        if axes[k, np.argmax(np.abs(axes[k]))] < 0:
            axes[k] = -axes[k]
    AB = (P - origin) @ axes.T
    ob = np.column_stack([AB.min(axis=0) - 0.5 - m, AB.max(axis=0) + 0.5 + m])
    if np.prod(ob[:, 1] - ob[:, 0]) >= (u1 - u0) * (v1 - v0):
        return image
    return SearchFrame(origin=origin, axes=axes, bounds=ob, oriented=True)


def grasp_bounds(depth: np.ndarray, mask: np.ndarray, config: GraspSearchConfig | None = None) -> np.ndarray:
    """Search bounds (4, 2) of the search point ``(u, v, δ, θ)`` (or ``(a, b, δ, θ)`` in an oriented frame,
    :func:`search_frame`) for a mask: the centre's box, the depth offsets, [−π/2, π/2]."""
    cfg = config or GraspSearchConfig()
    depth, mask = _check_inputs(depth, mask)
    return _bounds(search_frame(mask, cfg), cfg)


def _bounds(frame: SearchFrame, cfg: GraspSearchConfig) -> np.ndarray:
    """(4, 2) bounds: the frame's centre box, the depth offsets, [−π/2, π/2]."""
    return np.vstack([frame.bounds, [[cfg.depth_offset_min, cfg.depth_offset_max], [-np.pi / 2, np.pi / 2]]])


@dataclass(frozen=True, eq=False)
class GraspObjective:
    """The landscape :func:`plan_grasp` searches: search point ``(u, v, δ, θ)`` (or ``(a, b, δ, θ)``,
    :class:`SearchFrame`) ``-> quality``, outside-mask points at ``outside_value``; callable on ``(n, 4)`` search
    points, returning ``(n,)`` float64.

    Attributes:
        bounds: (4, 2) search bounds (:func:`grasp_bounds`).
        depth: (H, W) float64 depth, metres.
        mask: (H, W) bool, the mask's pixels with a valid depth.
        quality_fn: the batched quality function on image grasps ``[u, v, z, θ]``.
        outside_value: the score of a point whose centre pixel is outside the mask.
        frame: the :class:`SearchFrame` of the centre's coordinates.
        design: :attr:`GraspSearchConfig.design`, what :meth:`design_map` does.
    """

    bounds: np.ndarray
    depth: np.ndarray
    mask: np.ndarray
    quality_fn: Callable[[np.ndarray], np.ndarray]
    outside_value: float
    frame: SearchFrame
    design: str = "when_missed"

    def to_image(self, S: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(n, 4) search points -> image grasps (n, 4) ``[u, v, z = depth + δ, θ in [−π/2, π/2)]`` and
        inside-mask flags (n,) (a centre off the image is outside)."""
        H, W = self.depth.shape
        G = S.copy()
        G[:, :2] = self.frame.to_pixels(S[:, :2])
        ui = np.clip(np.rint(G[:, 0]).astype(np.int64), 0, W - 1)
        vi = np.clip(np.rint(G[:, 1]).astype(np.int64), 0, H - 1)
        on_image = (G[:, 0] >= 0) & (G[:, 0] <= W - 1) & (G[:, 1] >= 0) & (G[:, 1] <= H - 1)
        inside = self.mask[vi, ui] & on_image
        G[:, 2] = self.depth[vi, ui] + S[:, 2]
        G[:, 3] = np.mod(S[:, 3] + np.pi / 2, np.pi) - np.pi / 2  # θ in [−π/2, π/2)
        return G, inside

    def design_map(self, U: np.ndarray) -> np.ndarray:
        """Design points (n, 4) in the unit cube of ``bounds`` -> the same points with their centre moved onto
        the mask: (n, 4) float64 (the :class:`~rtg.bo_search.search.Search` ``design_map``). With ``design``
        ``"when_missed"`` the points are returned unchanged when any of their centres is on the mask; with
        ``"box"`` always unchanged.

        The centre's two unit coordinates ``(s_u, s_v)`` go through the inverse distribution function of a
        point uniform on the mask's pixels (its Rosenblatt transform): ``s_v`` picks the image row by the
        cumulative pixel count of the rows, ``s_u`` the pixel within that row, and the fractional parts place
        the point within ±0.35 px of that pixel's centre (inside the pixel and inside the box in any frame). A
        uniform or Sobol design in the cube becomes a uniform, stratified one on the mask, so a thin or ragged
        mask that fills a few per cent of its box still gets every design point; ``δ`` and ``θ`` are unchanged.
        """
        U = np.array(U, dtype=np.float64)
        if self.design == "box" or (self.design == "when_missed" and self.to_image(
                self.bounds[:, 0] + U * (self.bounds[:, 1] - self.bounds[:, 0]))[1].any()):
            return U
        rows, cols = np.nonzero(self.mask)  # row-major: rows ascending, columns ascending within a row
        n = rows.size
        t = np.clip(U[:, 1], 0.0, 1.0) * n
        k = np.minimum(t.astype(np.int64), n - 1)
        r = rows[k]
        start = np.searchsorted(rows, r, side="left")
        count = np.searchsorted(rows, r, side="right") - start
        fv = np.clip((t - start) / count, 0.0, 1.0)
        w = np.clip(U[:, 0], 0.0, 1.0) * count
        j = np.minimum(w.astype(np.int64), count - 1)
        fu = np.clip(w - j, 0.0, 1.0)
        uv = np.column_stack([cols[start + j] + 0.7 * (fu - 0.5), r + 0.7 * (fv - 0.5)])
        fr = self.frame
        ab = (uv - fr.origin) @ fr.axes.T if fr.oriented else uv
        lo, hi = self.bounds[:2, 0], self.bounds[:2, 1]
        U[:, :2] = np.clip((ab - lo) / (hi - lo), 0.0, 1.0)
        return U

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
        config: :class:`GraspSearchConfig` (bounds margin, oriented box, depth offsets, outside value).

    Raises:
        InputError: depth/mask shapes; SearchError: no mask pixel with a valid depth.
    """
    cfg = config or GraspSearchConfig()
    depth, mask = _check_inputs(depth, mask)
    fr = search_frame(mask, cfg)
    return GraspObjective(bounds=_bounds(fr, cfg), depth=depth, mask=mask, quality_fn=quality_fn,
                          outside_value=float(cfg.outside_value), frame=fr, design=cfg.design)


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
    if cfg.design != "box":
        kwargs.setdefault("design_map", obj.design_map)
    if method != "cem":
        kwargs.setdefault("batch_size", cfg.batch_size)
    if method in ("ucb", "ei"):
        kwargs.setdefault("inner", cfg.inner)
        kwargs.setdefault("n_init", min(int(cfg.gp_n_init), int(budget)))
    searcher = METHODS[method](bounds, budget, periodic={3: np.pi}, **kwargs)
    res = searcher.maximize(objective, rng)
    G, inside = to_image(res.X)
    score = np.where(inside & np.isfinite(res.y), res.y, -np.inf)
    if not np.isfinite(score).any():
        raise SearchError(f"plan_grasp: none of the {budget} grasps tried had its centre inside the mask with a "
                          f"finite quality; increase the budget or check the mask")
    ib = int(np.argmax(score))
    return GraspPlan(grasp=G[ib].copy(), quality=float(res.y[ib]), method=method, bounds=bounds, result=res,
                     grasps=G, inside=inside, frame=obj.frame)
