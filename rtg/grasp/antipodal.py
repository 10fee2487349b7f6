"""Antipodal grasp sampling on a depth image (after Dex-Net 2.0's ``AntipodalDepthImageGraspSampler``).

1. Holes are filled (:func:`rtg.grasp.crop.fill_depth_holes`); depth gradients are the 3×3 Sobel
   derivatives / 8 (metres per pixel, equal to central differences on a ramp). Edge pixels are those with a
   gradient magnitude above ``depth_grad_thresh``; with a mask, only edge pixels within
   ``mask_dilation_px`` of the mask count (a depth step has one edge pixel on each side).
2. The 2-D surface normal of an edge pixel is its unit gradient; it points towards larger depth, i.e. out of
   the object seen in front of the background.
3. Pair search along lines: from a random edge pixel i, march inwards along −n_i turned by a random angle
   within the friction cone (half angle atan μ), up to the maximal jaw width in pixels at that depth; the
   partner j is the first edge pixel on that line whose own friction cone contains the line back to i
   (n_j · v̂ ≥ cos atan μ with v̂ the unit pixel vector i → j) and for which v̂ is inside i's cone too.
4. The contact distance in metres is ``|v| px · z_near / fx`` with z_near the smaller contact depth; it must
   lie in [min_width, max_width]. The grasp centre is the midpoint (inside the mask if one is given), θ the
   image angle of v, and the gripper depth z is the smallest depth along the jaw segment (the top of the
   object between the jaws) plus U(depth_offset_min, depth_offset_max) — cut, unless ``finger_clearance``
   is None, so that the fingertips (FINGER_TIP_Z beyond the TCP) stay ``finger_clearance`` above the
   smallest depth in the regions the open fingers sweep through (table, neighbours); grasps without any
   room are dropped.
5. A candidate closer than ``min_grasp_dist_px`` in centre and ``min_grasp_angle`` in θ (mod π) to an
   already accepted grasp is dropped.

Everything random comes from the ``rng`` argument: the same generator state gives the same grasps.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import cv2
import numpy as np

from rtg.camera import check_intrinsics
from rtg.errors import ConfigError, InputError
from rtg.grasp.crop import fill_depth_holes
from rtg.grasp.types import (
    DEPTH_OFFSET_RANGE,
    FINGER_THICKNESS,
    FINGER_TIP_Z,
    FINGER_WIDTH,
    PANDA_MAX_WIDTH,
    wrap_angle,
)

__all__ = ["AntipodalConfig", "sample_antipodal", "depth_edges"]


@dataclass(frozen=True)
class AntipodalConfig:
    """Parameters of :func:`sample_antipodal`.

    Attributes:
        friction_coef: μ of the friction-cone test (cone half angle atan μ), ≥ 0.
        depth_grad_thresh: edge threshold on the depth-gradient magnitude, metres per pixel.
        max_width: largest contact distance, metres (≤ the gripper opening).
        min_width: smallest contact distance, metres.
        depth_offset_min: smallest gripper depth below the object's top surface, metres.
        depth_offset_max: largest gripper depth below the object's top surface, metres.
        min_grasp_dist_px: two grasps closer than this in centre (pixels) …
        min_grasp_angle: … and than this in θ (radians, mod π) are duplicates.
        mask_dilation_px: edge pixels may lie this many pixels outside the mask (the background side of a step).
        seeds_per_grasp: edge pixels tried per requested grasp before giving up.
        gripper_width: opening of the fingers before closing, metres (for the clearance check).
        finger_clearance: the fingertips must stay this far (metres, along the optical axis) above
            whatever the depth image shows where the open fingers sweep in; the gripper depth range is cut
            accordingly and grasps without room are dropped. ``None`` disables the check (plain Dex-Net).
    """

    friction_coef: float = 0.6
    depth_grad_thresh: float = 0.0025
    max_width: float = PANDA_MAX_WIDTH
    min_width: float = 0.0
    depth_offset_min: float = DEPTH_OFFSET_RANGE[0]
    depth_offset_max: float = DEPTH_OFFSET_RANGE[1]
    min_grasp_dist_px: float = 2.5
    min_grasp_angle: float = math.radians(10.0)
    mask_dilation_px: int = 2
    seeds_per_grasp: int = 20
    gripper_width: float = PANDA_MAX_WIDTH
    finger_clearance: float | None = 0.002

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name == "finger_clearance" and value is None:
                continue
            if not isinstance(value, int | float) or not math.isfinite(value):
                raise ConfigError(f"AntipodalConfig.{f.name}: expected a finite number, found {value!r}")
        checks = [
            ("friction_coef", self.friction_coef >= 0, ">= 0"),
            ("depth_grad_thresh", self.depth_grad_thresh > 0, "> 0"),
            ("max_width", 0 < self.max_width <= PANDA_MAX_WIDTH + 1e-12, f"in (0, {PANDA_MAX_WIDTH}] m"),
            ("min_width", 0 <= self.min_width < self.max_width, "in [0, max_width)"),
            ("depth_offset_min", self.depth_offset_min >= 0, ">= 0"),
            ("depth_offset_max", self.depth_offset_max >= self.depth_offset_min, ">= depth_offset_min"),
            ("min_grasp_dist_px", self.min_grasp_dist_px >= 0, ">= 0"),
            ("min_grasp_angle", 0 <= self.min_grasp_angle <= math.pi / 2, "in [0, pi/2]"),
            ("mask_dilation_px", isinstance(self.mask_dilation_px, int) and self.mask_dilation_px >= 0, "int >= 0"),
            ("seeds_per_grasp", isinstance(self.seeds_per_grasp, int) and self.seeds_per_grasp >= 1, "int >= 1"),
            ("gripper_width", 0 < self.gripper_width <= PANDA_MAX_WIDTH + 1e-12, f"in (0, {PANDA_MAX_WIDTH}] m"),
            ("finger_clearance", self.finger_clearance is None or self.finger_clearance >= 0, "None or >= 0"),
        ]
        for name, ok, expected in checks:
            if not ok:
                raise ConfigError(f"AntipodalConfig.{name}: expected {expected}, found {getattr(self, name)!r}")


def depth_edges(depth: np.ndarray, thresh: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Depth gradients and edge pixels.

    Args:
        depth: (H, W) float depth without holes, metres.
        thresh: gradient-magnitude threshold, metres per pixel.

    Returns:
        ``(gx, gy, edges)``: (H, W) float32 derivatives along u (columns) and v (rows), metres per pixel, and
        the (H, W) bool edge map ``hypot(gx, gy) > thresh``.
    """
    d = np.asarray(depth, dtype=np.float32)
    gx = cv2.Sobel(d, cv2.CV_32F, 1, 0, ksize=3, borderType=cv2.BORDER_REPLICATE) / 8.0
    gy = cv2.Sobel(d, cv2.CV_32F, 0, 1, ksize=3, borderType=cv2.BORDER_REPLICATE) / 8.0
    return gx, gy, np.hypot(gx, gy) > thresh


def _swept_min_depth(
    d: np.ndarray,
    ix: np.ndarray,
    iy: np.ndarray,
    jx: np.ndarray,
    jy: np.ndarray,
    cu: np.ndarray,
    cv: np.ndarray,
    surface: np.ndarray,
    fx: float,
    gripper_width: float,
) -> np.ndarray:
    """(M,) smallest depth under the two finger sweeps: from 1.5 px outside each contact to the open finger's
    outer face, at three offsets across the finger width (pixel sizes taken at the surface depth)."""
    H, W = d.shape
    ax, ay = jx - ix, jy - iy
    norm = np.maximum(np.hypot(ax, ay), 1e-12)
    ax, ay = ax / norm, ay / norm
    px_per_m = fx / surface
    outer = (gripper_width / 2 + FINGER_THICKNESS) * px_per_m  # from the centre, pixels
    half_w = FINGER_WIDTH / 2 * px_per_m
    steps = np.linspace(0.0, 1.0, 24)
    across = np.array([-1.0, 0.0, 1.0])
    best = np.full(len(ix), np.inf)
    for ex, ey, sgn in ((jx, jy, 1.0), (ix, iy, -1.0)):
        start = np.hypot(ex - cu, ey - cv) + 1.5
        dist = start[:, None] + (np.maximum(outer - start, 0.0))[:, None] * steps[None, :]  # (M, 24)
        bx = cu[:, None] + sgn * ax[:, None] * dist
        by = cv[:, None] + sgn * ay[:, None] * dist
        for a in across:
            qx = np.clip(np.rint(bx - ay[:, None] * a * half_w[:, None]), 0, W - 1).astype(np.int64)
            qy = np.clip(np.rint(by + ax[:, None] * a * half_w[:, None]), 0, H - 1).astype(np.int64)
            best = np.minimum(best, d[qy, qx].min(axis=1))
    return best


def sample_antipodal(
    depth: np.ndarray,
    K: np.ndarray,
    rng: np.random.Generator,
    n: int,
    *,
    mask: np.ndarray | None = None,
    config: AntipodalConfig | None = None,
) -> np.ndarray:
    """Sample up to ``n`` antipodal image grasps on a depth image.

    Args:
        depth: (H, W) float depth image, metres along the optical axis (holes are filled first).
        K: (3, 3) intrinsics, pixels.
        rng: the only source of randomness.
        n: number of grasps wanted, ≥ 0.
        mask: optional (H, W) bool (or 0/1) object mask; grasp centres lie inside it.
        config: sampler parameters (defaults: :class:`AntipodalConfig`).

    Returns:
        (M, 4) float64 ``[u px, v px, z m, theta rad]`` with M ≤ n (fewer when the image has too few
        antipodal pairs), θ in [−π/2, π/2), in the order found.

    Raises:
        InputError: bad shapes or arguments.
    """
    cfg = config if config is not None else AntipodalConfig()
    K = check_intrinsics(K)
    depth = np.asarray(depth)
    if depth.ndim != 2:
        raise InputError(f"depth: expected shape (H, W), found {depth.shape}")
    if not isinstance(n, int | np.integer) or n < 0:
        raise InputError(f"n: expected an integer >= 0, found {n!r}")
    if not isinstance(rng, np.random.Generator):
        raise InputError(f"rng: expected a numpy.random.Generator, found {type(rng).__name__}")
    H, W = depth.shape
    if mask is not None:
        mask = np.asarray(mask)
        if mask.shape != (H, W):
            raise InputError(f"mask: expected shape {(H, W)}, found {mask.shape}")
        mask = mask.astype(bool)
    empty = np.zeros((0, 4), dtype=np.float64)
    if n == 0 or (mask is not None and not mask.any()):
        return empty
    d = fill_depth_holes(depth)
    gx, gy, edges = depth_edges(d, cfg.depth_grad_thresh)
    if mask is not None:
        r = cfg.mask_dilation_px
        near = cv2.dilate(mask.astype(np.uint8), np.ones((2 * r + 1, 2 * r + 1), np.uint8)) > 0 if r else mask
        edges &= near
    edge_idx = np.flatnonzero(edges)
    if edge_idx.size == 0:
        return empty
    mag = np.hypot(gx, gy)
    nx = np.where(edges, gx / np.maximum(mag, 1e-12), 0.0).astype(np.float64)
    ny = np.where(edges, gy / np.maximum(mag, 1e-12), 0.0).astype(np.float64)
    fx = K[0, 0]
    alpha = math.atan(cfg.friction_coef)
    cos_alpha = math.cos(alpha) - 1e-9

    # 1. seeds and search directions
    n_seeds = int(n) * cfg.seeds_per_grasp
    seeds = rng.choice(edge_idx, size=n_seeds, replace=True)
    phi = rng.uniform(-alpha, alpha, size=n_seeds)
    offsets = rng.uniform(0.0, 1.0, size=n_seeds)  # position of z inside the allowed depth interval

    def candidates(sl: slice) -> np.ndarray:
        """(C, 4) candidate grasps from the seeds in ``sl`` (steps 2–4 of the module docstring)."""
        si, sj = np.divmod(seeds[sl], W)  # row (v), column (u)
        px, py = sj.astype(np.float64), si.astype(np.float64)
        inx, iny = -nx[si, sj], -ny[si, sj]
        c, s = np.cos(phi[sl]), np.sin(phi[sl])
        dx, dy = c * inx - s * iny, s * inx + c * iny
        z_seed = d[si, sj].astype(np.float64)
        t_max = np.ceil(cfg.max_width * fx / z_seed).astype(np.int64) + 1
        T = int(t_max.max())

        # 2. march along the lines: (seeds in the chunk, T)
        t = np.arange(1, T + 1, dtype=np.float64)
        qx = np.rint(px[:, None] + dx[:, None] * t).astype(np.int64)
        qy = np.rint(py[:, None] + dy[:, None] * t).astype(np.int64)
        inside = (qx >= 0) & (qx < W) & (qy >= 0) & (qy < H) & (t[None, :] <= t_max[:, None])
        qxc, qyc = np.clip(qx, 0, W - 1), np.clip(qy, 0, H - 1)
        vx, vy = qxc - px[:, None], qyc - py[:, None]
        vnorm = np.maximum(np.hypot(vx, vy), 1e-12)
        vhx, vhy = vx / vnorm, vy / vnorm
        cone_j = (nx[qyc, qxc] * vhx + ny[qyc, qxc] * vhy) >= cos_alpha
        cone_i = (inx[:, None] * vhx + iny[:, None] * vhy) >= cos_alpha
        hit = inside & edges[qyc, qxc] & cone_j & cone_i & (vnorm >= 1.0)
        has = hit.any(axis=1)
        first = np.argmax(hit, axis=1)
        # Surface depth along the segment i → j: the running minimum of the sampled depths.
        dline = np.where(inside, d[qyc, qxc], np.inf)
        run_min = np.minimum(np.minimum.accumulate(dline, axis=1), z_seed[:, None])

        rows = np.flatnonzero(has)
        fj = first[rows]
        jx, jy = qxc[rows, fj].astype(np.float64), qyc[rows, fj].astype(np.float64)
        ix, iy = px[rows], py[rows]
        dist_px = np.hypot(jx - ix, jy - iy)
        z_near = np.minimum(z_seed[rows], d[jy.astype(np.int64), jx.astype(np.int64)])
        width_m = dist_px * z_near / fx
        ok = (width_m <= cfg.max_width) & (width_m >= cfg.min_width)
        cu, cv = (ix + jx) / 2.0, (iy + jy) / 2.0
        if mask is not None:
            ok &= mask[np.rint(cv).astype(np.int64), np.rint(cu).astype(np.int64)]
        theta = wrap_angle(np.arctan2(jy - iy, jx - ix))
        surface = run_min[rows, fj]
        z_hi = surface + cfg.depth_offset_max
        if cfg.finger_clearance is not None:
            # The fingers sweep from their open position to the contacts: what lies there (table, other objects)
            # must stay below the fingertips, FINGER_TIP_Z beyond the TCP along the optical axis.
            obstacle = _swept_min_depth(d, ix, iy, jx, jy, cu, cv, surface, fx, cfg.gripper_width)
            z_hi = np.minimum(z_hi, obstacle - FINGER_TIP_Z - cfg.finger_clearance)
        z_lo = surface + cfg.depth_offset_min
        ok &= z_hi >= z_lo
        z = z_lo + offsets[sl][rows] * np.maximum(z_hi - z_lo, 0.0)
        return np.column_stack([cu, cv, z, theta])[ok]

    # 3. greedy de-duplication in seed order, seeds processed in chunks (bounded memory, early stop)
    accepted: list[np.ndarray] = []
    acc = np.zeros((0, 4))
    chunk = 1024
    for start in range(0, n_seeds, chunk):
        for g in candidates(slice(start, min(n_seeds, start + chunk))):
            if len(acc):
                close = np.hypot(acc[:, 0] - g[0], acc[:, 1] - g[1]) < cfg.min_grasp_dist_px
                dth = np.abs(wrap_angle(acc[:, 3] - g[3]))
                if np.any(close & (dth < cfg.min_grasp_angle)):
                    continue
            accepted.append(g)
            acc = np.asarray(accepted)
            if len(accepted) >= n:
                return acc
    return acc if len(accepted) else empty
