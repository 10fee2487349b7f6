"""The supporting table: the plane the objects stand on, its extent, and which regions rest on it.

A real view holds several planes: the table top, the floor beyond and below it, walls, chair seats, other
tables, the faces of boxes. The largest is often the floor. :func:`find_supporting_table` therefore

1. works on a block-averaged copy of the point cloud (about 160×120 cells; blocks that straddle a depth step
   are dropped), with per-cell normals;
2. extracts up to ``max_planes`` planes by sequential RANSAC (half of the hypotheses from three points
   anywhere, half from three points close together in the image, so that small planes are found too);
   inliers lie within ``max(plane_threshold_m, 3 · depth_noise_rel · z²)`` of the plane (depth noise grows
   with z²) and have a normal within ``normal_tolerance_deg`` of it; each plane's inliers split into
   connected image regions, each a *candidate*, refitted on its own inliers;
3. scores each candidate by its *support*: the pixels of regions above it (above the noise floor, and none of
   their pixels ``max_height_m`` or higher: furniture is not an object) whose foot — the point projected along
   the normal onto the plane — falls inside the candidate's convex hull in the image, and that either rest on it
   (points within ``rest_tolerance_m`` of the plane next to its inliers) or do not touch the image border;
4. keeps the candidates parallel to the orientation that holds the most plane area in view (the horizontal:
   table, floor, seats; a wall or a box face at an angle to it supports nothing), then drops a candidate that
   another candidate *stands on*: a parallel plane at least ``max_height_m`` above it whose footprint lies
   inside its hull (a table on the floor: the floor is never the support while the table is in view) — with all
   the candidates of that plane (within ``rest_tolerance_m``: the floor seen in pieces around the table) and the
   hull of their union; and one smaller than ``min_table_area_m2`` unless it covers ``min_table_fraction`` of
   the valid pixels;
5. picks the largest score among the rest, the score being ``support + 0.1 · area`` (pixels) weighted by
   how close the region lies to the image centre; the plane is then refitted on the full-resolution
   inliers of the chosen region, whose convex hull is the table's extent.

:func:`foot_pixels`, :func:`resting_regions` and :func:`hovering_regions` are the tests discovery applies to
its candidate regions against the chosen table. Everything is in the camera frame (OpenCV axes, metres).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import cv2
import numpy as np
from scipy import ndimage

from rtg.detect.geometry import Plane

__all__ = [
    "TableSettings",
    "TableEstimate",
    "find_supporting_table",
    "noise_threshold",
    "foot_pixels",
    "inside_mask",
    "resting_regions",
    "hovering_regions",
    "table_frame",
]

_WORK_CELLS = 19200  # about 160x120 cells at the working resolution


class TableSettings(Protocol):
    """The settings :func:`find_supporting_table` reads (:class:`rtg.detect.DiscoveryConfig` has them)."""

    plane_threshold_m: float
    ransac_iterations: int
    ransac_samples: int
    max_height_m: float
    min_height_m: float
    depth_jump: tuple[float, float]
    max_planes: int
    depth_noise_rel: float
    normal_tolerance_deg: float
    min_table_area_m2: float
    min_table_fraction: float
    parallel_tolerance_deg: float
    rest_tolerance_m: float


@dataclass(frozen=True, eq=False)
class TableEstimate:
    """The supporting table found in one frame.

    Attributes:
        plane: the table plane (camera frame, normal towards the camera), refitted on ``mask``.
        mask: (H, W) bool, the table's inlier pixels (the visible table top).
        extent: (H, W) bool, the convex hull of ``mask`` filled: the table's extent in the image.
        hull_px: (M, 2) int32 vertices (u column, v row) of that hull, pixels.
        hull_plane: (M, 2) float64 the same vertices in the table frame (:func:`table_frame`), metres.
        frame: (4, 4) float64 pose of the table frame in the camera frame (columns x, y, z = normal, origin).
        area_m2: metric area of the visible table top, square metres.
        support_px: pixels of the objects resting on it counted when the table was chosen (working
            resolution, scaled to full-resolution pixels).
        candidates: number of plane candidates considered.
    """

    plane: Plane
    mask: np.ndarray
    extent: np.ndarray
    hull_px: np.ndarray
    hull_plane: np.ndarray
    frame: np.ndarray
    area_m2: float
    support_px: int
    candidates: int


@dataclass(eq=False)
class _Candidate:
    normal: np.ndarray
    offset: float
    mask: np.ndarray  # working resolution
    hull: np.ndarray  # working resolution, filled convex hull
    area_m2: float
    px: int
    support: int = 0
    dominated: bool = False
    score: float = 0.0


def noise_threshold(z: np.ndarray, floor_m: float, noise_rel: float) -> np.ndarray:
    """Inlier distance at depth ``z``: ``max(floor_m, 3 · noise_rel · z²)``, metres (NaN where z is NaN)."""
    z = np.asarray(z, dtype=np.float64)
    return np.maximum(floor_m, 3.0 * noise_rel * z * z)


def table_frame(plane: Plane, K: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """A frame on the table plane: (4, 4) pose in the camera frame.

    z is the plane normal (towards the camera); the origin is where the ray through the image centre meets
    the plane (the foot of the camera centre when that ray is nearly parallel to it); x is the camera's x
    axis projected onto the plane, y = z × x.
    """
    n = np.asarray(plane.normal, dtype=np.float64)
    h, w = shape
    ray = np.array([(0.5 * (w - 1) - K[0, 2]) / K[0, 0], (0.5 * (h - 1) - K[1, 2]) / K[1, 1], 1.0])
    denom = float(n @ ray)
    if abs(denom) > 0.05 * np.linalg.norm(ray):
        origin = -plane.offset / denom * ray
    else:
        origin = -plane.offset * n
    ex = np.array([1.0, 0.0, 0.0]) - n[0] * n
    if np.linalg.norm(ex) < 1e-6:
        ex = np.array([0.0, 1.0, 0.0]) - n[1] * n
    ex /= np.linalg.norm(ex)
    ey = np.cross(n, ex)
    T = np.eye(4)
    T[:3, 0], T[:3, 1], T[:3, 2], T[:3, 3] = ex, ey, n, origin
    return T


def foot_pixels(points: np.ndarray, normal: np.ndarray, offset: float, K: np.ndarray) -> np.ndarray:
    """Image position of each point's foot on a plane (the point moved along the normal onto the plane).

    Args:
        points: (N, 3) float, camera frame, metres.
        normal, offset: the plane ``n · p + d = 0``.
        K: (3, 3) intrinsics of the image the pixels refer to.

    Returns:
        (N, 2) float64 (u, v) pixels; NaN where the foot is behind the camera or a point is not finite.
    """
    p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    h = p @ normal + offset
    f = p - h[:, None] * normal[None, :]
    with np.errstate(invalid="ignore", divide="ignore"):
        ok = np.isfinite(f).all(axis=1) & (f[:, 2] > 1e-6)
        z = np.where(ok, f[:, 2], 1.0)
        uv = np.stack([K[0, 0] * f[:, 0] / z + K[0, 2], K[1, 1] * f[:, 1] / z + K[1, 2]], axis=1)
    uv[~ok] = np.nan
    return uv


def inside_mask(uv: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """Whether image positions fall on ``mask``; positions beyond the border are clamped onto it.

    A foot beyond the image border counts as inside when the mask reaches that border there (the table may
    go on out of view); NaN positions are outside.

    Args:
        uv: (N, 2) float (u, v) pixels.
        mask: (H, W) bool.

    Returns:
        (N,) bool.
    """
    h, w = mask.shape
    ok = np.isfinite(uv).all(axis=1)
    out = np.zeros(len(uv), dtype=bool)
    if not ok.any():
        return out
    u = np.clip(np.round(uv[ok, 0]), 0, w - 1).astype(np.int64)
    v = np.clip(np.round(uv[ok, 1]), 0, h - 1).astype(np.int64)
    out[ok] = mask[v, u]
    return out


def _block_points(points: np.ndarray, valid: np.ndarray, s: int, jump_m: float, jump_rel: float
                  ) -> tuple[np.ndarray, np.ndarray]:
    """Block means of the valid points over s×s blocks: ((h, w, 3) float64 with NaN, (h, w) bool).

    A block counts when at least half of its pixels are valid and its depths span no depth step.
    """
    H, W = valid.shape
    h, w = H // s, W // s
    v = valid[: h * s, : w * s]
    z = np.ascontiguousarray(points[: h * s, : w * s, 2], dtype=np.float32)
    if s == 1:
        out = np.where(v[..., None], points[:h, :w], np.nan).astype(np.float64)
        return out, v.copy()
    p = np.where(v[..., None], points[: h * s, : w * s], np.float32(0.0)).astype(np.float32)
    cnt = cv2.resize(v.astype(np.float32), (w, h), interpolation=cv2.INTER_AREA) * float(s * s)
    sums = cv2.resize(p, (w, h), interpolation=cv2.INTER_AREA).astype(np.float64) * float(s * s)
    k = np.ones((s, s), np.uint8)
    zmax = cv2.dilate(np.where(v, z, np.float32(-np.inf)), k, anchor=(0, 0))[:: s, :: s][:h, :w]
    zmin = cv2.erode(np.where(v, z, np.float32(np.inf)), k, anchor=(0, 0))[:: s, :: s][:h, :w]
    ok = np.round(cnt) >= max(1, (s * s + 1) // 2)
    with np.errstate(invalid="ignore"):
        ok &= (zmax - zmin) <= np.maximum(jump_m, jump_rel * np.where(ok, zmax, 0.0))
    out = np.full((h, w, 3), np.nan)
    out[ok] = sums[ok] / cnt[ok, None]
    return out, ok


def _normals(p: np.ndarray) -> np.ndarray:
    """(h, w, 3) unit normals from central differences (towards the camera), NaN where undefined."""
    du = np.full_like(p, np.nan)
    dv = np.full_like(p, np.nan)
    if p.shape[1] >= 3:
        du[:, 1:-1] = p[:, 2:] - p[:, :-2]
    if p.shape[0] >= 3:
        dv[1:-1, :] = p[2:, :] - p[:-2, :]
    n = np.cross(du, dv)
    with np.errstate(invalid="ignore", divide="ignore"):
        norm = np.linalg.norm(n, axis=-1, keepdims=True)
        n = n / norm
        flip = np.einsum("ijk,ijk->ij", n, p) > 0
    n[flip] *= -1.0
    n[~np.isfinite(n).all(axis=-1)] = np.nan
    return n


def _fit_svd(p: np.ndarray) -> tuple[np.ndarray, float]:
    c = p.mean(axis=0)
    q = p - c
    _, vec = np.linalg.eigh(q.T @ q)
    n = vec[:, 0]
    d = float(-n @ c)
    if d < 0:
        n, d = -n, -d
    return n, d


def _ransac(P: np.ndarray, N: np.ndarray, thr: np.ndarray, grid_idx: np.ndarray, grid: np.ndarray,
            rng: np.random.Generator, iterations: int, samples: int, cos_tol: float
            ) -> tuple[np.ndarray, float, np.ndarray] | None:
    """One plane from (M, 3) points P with normals N; returns (normal, offset, (M,) inliers) or None."""
    M = len(P)
    if M < 3:
        return None
    half = iterations // 2
    idx = rng.integers(0, M, size=(iterations, 3))
    # local hypotheses: two partners within a window of the first point on the working grid
    h, w = grid.shape
    r0, c0 = np.divmod(grid_idx[idx[half:, 0]], w)
    rad = max(2, min(h, w) // 10)
    off = rng.integers(-rad, rad + 1, size=(iterations - half, 2, 2))
    rr = np.clip(r0[:, None] + off[:, :, 0], 0, h - 1)
    cc = np.clip(c0[:, None] + off[:, :, 1], 0, w - 1)
    partner = grid[rr, cc]  # index into P or -1
    use = partner >= 0
    idx[half:, 1:] = np.where(use, partner, idx[half:, 1:])
    a, b, c = P[idx[:, 0]], P[idx[:, 1]], P[idx[:, 2]]
    n = np.cross(b - a, c - a)
    norm = np.linalg.norm(n, axis=1)
    ok = norm > 1e-12
    if not ok.any():
        return None
    n = n[ok] / norm[ok, None]
    d = -np.einsum("ij,ij->i", n, a[ok])
    sel = rng.choice(M, size=samples, replace=False) if M > samples else np.arange(M)
    Ps, Ns, ts = P[sel], N[sel], thr[sel]
    with np.errstate(invalid="ignore"):
        hit = (np.abs(Ps @ n.T + d[None, :]) < ts[:, None]) & (np.abs(Ns @ n.T) > cos_tol)
    best = int(np.argmax(hit.sum(axis=0)))
    normal, offset = n[best], float(d[best])

    def inliers(nv: np.ndarray, dv: float) -> np.ndarray:
        with np.errstate(invalid="ignore"):
            return (np.abs(P @ nv + dv) < thr) & (np.abs(N @ nv) > cos_tol)

    inl = inliers(normal, offset)
    for _ in range(3):
        if inl.sum() < 3:
            break
        normal, offset = _fit_svd(P[inl])
        inl = inliers(normal, offset)
    return normal, offset, inl


def _hull_mask(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(filled convex hull of mask, (M, 2) int32 hull vertices (u, v))."""
    m8 = mask.astype(np.uint8)
    out = np.zeros(mask.shape, dtype=np.uint8)
    contours, _ = cv2.findContours(m8, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    if not contours:
        return out.astype(bool), np.zeros((0, 2), np.int32)
    pts = np.concatenate([c.reshape(-1, 2) for c in contours]).astype(np.int32)
    hull = cv2.convexHull(pts).reshape(-1, 2).astype(np.int32)
    cv2.fillConvexPoly(out, hull, 1)
    out |= m8
    return out.astype(bool), hull


def _area_m2(p: np.ndarray, normal: np.ndarray, fx: float, fy: float, cell_px: float) -> float:
    """Metric area of the surface seen by (N, 3) points on a plane, each standing for cell_px pixels."""
    if len(p) == 0:
        return 0.0
    r = np.linalg.norm(p, axis=1)
    cos = np.abs(p @ normal) / np.maximum(r, 1e-9)
    z = p[:, 2]
    # a pixel's solid angle times r² over the incidence cosine; pixel solid angle ≈ (z/r)³ / (fx fy)
    a = cell_px * (z / np.maximum(r, 1e-9)) ** 3 * r * r / (fx * fy) / np.maximum(cos, 0.05)
    return float(np.sum(a))


def find_supporting_table(points: np.ndarray, valid: np.ndarray, K: np.ndarray, config: TableSettings,
                          rng: np.random.Generator) -> tuple[TableEstimate | None, str]:
    """Find the table the objects stand on (see the module docstring for the method).

    Args:
        points: (H, W, 3) float camera-frame points, metres (NaN where invalid).
        valid: (H, W) bool, pixels with a usable depth.
        K: (3, 3) intrinsics, pixels.
        config: the settings (a :class:`rtg.detect.DiscoveryConfig`).
        rng: draws the RANSAC samples (same generator state, same table).

    Returns:
        (table, why): the table and "" when one is found, else (None, the reason in words).
    """
    H, W = valid.shape
    n_valid = int(valid.sum())
    s = max(1, min(int(round(np.sqrt(H * W / _WORK_CELLS))), H // 4, W // 4)) if min(H, W) >= 4 else 1
    pw, okw = _block_points(points, valid, s, *config.depth_jump)
    h, w = okw.shape
    nw = _normals(pw)
    okw &= np.isfinite(nw).all(axis=-1)
    n_ok = int(okw.sum())
    min_px = max(12, int(0.01 * n_ok))
    if n_ok < max(12, min_px):
        return None, (f"no table found: only {n_valid} pixels have a valid depth, too few on a smooth surface "
                      "to fit a plane")
    fx, fy = float(K[0, 0]), float(K[1, 1])
    Kw = K.astype(np.float64).copy()
    Kw[0, :] /= s
    Kw[1, :] /= s
    Kw[0, 2] = (K[0, 2] + 0.5) / s - 0.5
    Kw[1, 2] = (K[1, 2] + 0.5) / s - 0.5
    cos_tol = float(np.cos(np.radians(config.normal_tolerance_deg)))
    z = np.nan_to_num(pw[..., 2], nan=0.0)
    thr_w = noise_threshold(z, config.plane_threshold_m, config.depth_noise_rel)
    remaining = okw.copy()
    cands: list[_Candidate] = []
    fragments: list[_Candidate] = []  # too small to be a table, but may be a piece of one
    min_frag = max(4, min_px // 8)
    close = np.ones((3, 3), np.uint8)
    for _ in range(config.max_planes):
        flat = np.flatnonzero(remaining)
        if len(flat) < min_px:
            break
        grid = np.full(h * w, -1, dtype=np.int64)
        grid[flat] = np.arange(len(flat))
        P = pw.reshape(-1, 3)[flat]
        N = nw.reshape(-1, 3)[flat]
        res = _ransac(P, N, thr_w.reshape(-1)[flat], flat, grid.reshape(h, w), rng, config.ransac_iterations,
                      config.ransac_samples, cos_tol)
        if res is None:
            break
        _, _, inl = res
        if int(inl.sum()) < min_px:
            break
        inl_mask = np.zeros(h * w, dtype=bool)
        inl_mask[flat[inl]] = True
        inl_mask = inl_mask.reshape(h, w)
        remaining &= ~inl_mask
        closed = cv2.morphologyEx(inl_mask.astype(np.uint8), cv2.MORPH_CLOSE, close).astype(bool)
        n_cc, cc, stats, _ = cv2.connectedComponentsWithStats(closed.astype(np.uint8), connectivity=8)
        for j in range(1, n_cc):
            if stats[j, cv2.CC_STAT_AREA] < min_frag:
                continue
            comp = (cc == j) & inl_mask
            if int(comp.sum()) < min_frag:
                continue
            cp = pw[comp]
            normal, offset = _fit_svd(cp)
            hull, _ = _hull_mask(comp)
            c = _Candidate(normal=normal, offset=offset, mask=comp, hull=hull,
                           area_m2=_area_m2(cp, normal, fx, fy, float(s * s)), px=int(comp.sum()))
            (cands if c.px >= min_px else fragments).append(c)
    if not cands:
        return None, "no table found: no plane holds enough of the valid depth pixels"
    border = np.zeros((h, w), dtype=bool)
    border[[0, -1], :] = True
    border[:, [0, -1]] = True
    for c in cands:
        c.support = _support(c, pw, okw, Kw, thr_w, border, config, s)
    # a plane that another parallel candidate stands on (the floor under a table) is not the support; the floor
    # is often seen in pieces (the table hides its middle), so the test is on all the pieces of one plane
    cos_par = float(np.cos(np.radians(config.parallel_tolerance_deg)))
    for a in cands:
        if a.dominated:
            continue
        plane = [c for c in cands if float(a.normal @ c.normal) >= cos_par
                 and abs(c.offset - a.offset) <= config.rest_tolerance_m]
        hull = _hull_mask(np.logical_or.reduce([c.mask for c in plane]))[0] if len(plane) > 1 else a.hull
        for b in cands:
            if b in plane or abs(float(a.normal @ b.normal)) < cos_par or b.area_m2 < config.min_table_area_m2:
                continue
            pb = pw[b.mask]
            elev = float(np.median(pb @ a.normal + a.offset))
            if elev < config.max_height_m:
                continue
            if np.mean(inside_mask(foot_pixels(pb, a.normal, a.offset, Kw), hull)) >= 0.5:
                for c in plane:
                    c.dominated = True
                break
    # the horizontal: the orientation shared by the most plane area in view (table, floor, other tables, seats);
    # a candidate at an angle to it is a wall or the face of a box, which supports nothing
    par_area = [sum(b.area_m2 for b in cands if abs(float(a.normal @ b.normal)) >= cos_par) for a in cands]
    up = cands[int(np.argmax(par_area))].normal
    big = [c for c in cands if c.area_m2 >= config.min_table_area_m2 or c.px >= config.min_table_fraction * n_ok]
    level = [c for c in big if abs(float(c.normal @ up)) >= cos_par] or big
    pool = [c for c in level if not c.dominated] or level
    if not pool:
        return None, (f"no table found: the largest plane ({max(c.area_m2 for c in cands):.3f} m²) is smaller "
                      f"than min_table_area_m2={config.min_table_area_m2}")
    diag = float(np.hypot(h, w))
    for c in pool:
        vs, us = np.nonzero(c.hull)
        dc = float(np.hypot(us.mean() - 0.5 * (w - 1), vs.mean() - 0.5 * (h - 1))) / (0.5 * diag)
        c.score = (c.support + 0.1 * c.px) * (1.0 / (1.0 + dc))
    best = max(pool, key=lambda c: c.score)
    best = _merge_pieces(best, [c for c in cands + fragments if c is not best], pw, okw, thr_w, cos_par)
    table = _full_resolution(best, points, valid, K, config, s, len(cands))
    if table is None:
        return None, "no table found: the chosen plane has too few inliers at full resolution"
    return table, ""


def _merge_pieces(best: _Candidate, others: list[_Candidate], pw: np.ndarray, okw: np.ndarray,
                  thr_w: np.ndarray, cos_par: float) -> _Candidate:
    """Join to ``best`` the other pieces of the same table top (split off by objects standing on it).

    A piece joins when it is coplanar with ``best`` (parallel, its points within the inlier distance of the
    plane) and the hull of the union adds almost no pixel lying below the plane (no floor between them:
    another table at the same height stays apart).
    """
    mask, hull = best.mask.copy(), best.hull.copy()
    todo = sorted(others, key=lambda c: -c.px)
    changed = True
    while changed:
        changed = False
        for c in list(todo):
            if abs(float(c.normal @ best.normal)) < cos_par:
                continue
            pc = pw[c.mask]
            if np.median(np.abs(pc @ best.normal + best.offset)) > np.median(thr_w[c.mask]):
                continue
            union_hull, _ = _hull_mask(mask | c.mask)
            new = union_hull & ~hull & ~c.hull
            with np.errstate(invalid="ignore"):
                below = new & okw & ((pw @ best.normal + best.offset) < -np.maximum(0.02, 3.0 * thr_w))
            if below.sum() > 0.05 * max(int(new.sum()), 1):
                continue
            mask |= c.mask
            hull = union_hull
            todo.remove(c)
            changed = True
    if mask.sum() == best.mask.sum():
        return best
    normal, offset = _fit_svd(pw[mask])
    return _Candidate(normal=normal, offset=offset, mask=mask, hull=hull, area_m2=best.area_m2, px=int(mask.sum()),
                      support=best.support, score=best.score)


def _support(c: _Candidate, pw: np.ndarray, okw: np.ndarray, Kw: np.ndarray, thr_w: np.ndarray,
             border: np.ndarray, config: TableSettings, s: int) -> int:
    """Pixels (full-resolution count) of blobs above candidate ``c`` that stand on it.

    A blob is a connected region above the plane whose foot lies inside its hull; one that reaches
    ``max_height_m`` or higher is furniture (a table, a cabinet, a wall) standing there, not an object.
    """
    with np.errstate(invalid="ignore"):
        hgt = pw @ c.normal + c.offset
        obj = okw & ~c.mask & (hgt > np.maximum(2.0 * config.min_height_m, 2.0 * thr_w))
    if not obj.any():
        return 0
    feet = inside_mask(foot_pixels(pw[obj], c.normal, c.offset, Kw), c.hull)
    keep = np.zeros_like(obj)
    keep[obj] = feet
    n_cc, cc = cv2.connectedComponents(keep.astype(np.uint8), connectivity=8)
    if n_cc <= 1:
        return 0
    tall = ndimage.maximum(np.where(keep, hgt, 0.0), cc, np.arange(n_cc)) >= config.max_height_m
    with np.errstate(invalid="ignore"):
        low = okw & (hgt < config.rest_tolerance_m + thr_w)
    near_table = cv2.dilate(c.mask.astype(np.uint8), np.ones((5, 5), np.uint8)).astype(bool)
    low_near = cv2.dilate((low & near_table).astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool)
    idx = np.arange(n_cc)
    size = ndimage.sum_labels(np.ones_like(cc), cc, idx)
    touches = ndimage.maximum(border, cc, idx).astype(bool)
    rests = ndimage.maximum(low_near, cc, idx).astype(bool)
    ok = (size >= 3) & (rests | ~touches) & ~tall
    ok[0] = False
    return int(size[ok].sum()) * s * s


def _full_resolution(c: _Candidate, points: np.ndarray, valid: np.ndarray, K: np.ndarray,
                     config: TableSettings, s: int, n_cands: int) -> TableEstimate | None:
    H, W = valid.shape
    region = np.zeros((H, W), dtype=np.uint8)
    h, w = c.mask.shape
    region[: h * s, : w * s] = cv2.resize(c.mask.astype(np.uint8), (w * s, h * s), interpolation=cv2.INTER_NEAREST)
    region = cv2.dilate(region, np.ones((2 * s + 1, 2 * s + 1), np.uint8)).astype(bool) & valid
    n_reg = int(region.sum())
    if n_reg < 3:
        return None
    t = max(1, int(np.sqrt(n_reg / 20000)))  # fit on about 20000 points
    P = points[::t, ::t][region[::t, ::t]]
    thr = noise_threshold(P[:, 2], config.plane_threshold_m, config.depth_noise_rel).astype(np.float32)
    normal, offset = c.normal, c.offset

    def inliers(n: np.ndarray, d: float) -> np.ndarray:
        return np.abs(P @ n.astype(np.float32) + np.float32(d)) < thr

    inl = inliers(normal, offset)
    for _ in range(3):
        if inl.sum() < 3:
            break
        normal, offset = _fit_svd(P[inl].astype(np.float64))
        inl = inliers(normal, offset)
    if inl.sum() < 3:
        return None
    pm = P[inl].astype(np.float64)
    resid = pm @ normal + offset
    z = np.nan_to_num(points[..., 2], nan=0.0)
    thr_full = np.maximum(np.float32(config.plane_threshold_m), np.float32(3.0 * config.depth_noise_rel) * z * z)
    with np.errstate(invalid="ignore"):
        mask = region & (np.abs(points @ normal.astype(np.float32) + np.float32(offset)) < thr_full)
    if mask.sum() < 3:
        return None
    plane = Plane(normal=normal, offset=float(offset), inlier_fraction=float(mask.sum() / max(valid.sum(), 1)),
                  rms_m=float(np.sqrt(np.mean(resid**2))))
    extent, hull = _hull_mask(mask)
    T = table_frame(plane, K, (H, W))
    rays = np.stack([(hull[:, 0] - K[0, 2]) / K[0, 0], (hull[:, 1] - K[1, 2]) / K[1, 1], np.ones(len(hull))], axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        t = -plane.offset / (rays @ plane.normal)
    hp = rays * t[:, None] - T[:3, 3]
    hull_plane = np.stack([hp @ T[:3, 0], hp @ T[:3, 1]], axis=1)
    area = _area_m2(pm, normal, float(K[0, 0]), float(K[1, 1]), float(mask.sum()) / max(len(pm), 1))
    return TableEstimate(plane=plane, mask=mask, extent=extent, hull_px=hull, hull_plane=hull_plane, frame=T,
                         area_m2=area, support_px=int(c.support), candidates=n_cands)


def resting_regions(labels: np.ndarray, height: np.ndarray, table_mask: np.ndarray, z: np.ndarray,
                    config: TableSettings) -> np.ndarray:
    """Which labelled regions show a base resting on the table.

    A region rests when some of its pixels lie within ``rest_tolerance_m`` (plus the depth noise) of the
    plane next to a visible table pixel (within a few pixels in the image).

    Args:
        labels: (H, W) int region labels 0..R.
        height: (H, W) float metres above the plane (NaN at holes).
        table_mask: (H, W) bool table inliers.
        z: (H, W) float depth, metres (NaN at holes).
        config: the settings.

    Returns:
        (R + 1,) bool, index = label (entry 0 is False).
    """
    R = int(labels.max())
    thr = noise_threshold(np.nan_to_num(z, nan=0.0), config.plane_threshold_m, config.depth_noise_rel)
    with np.errstate(invalid="ignore"):
        low = (height < config.rest_tolerance_m + thr) & (labels > 0)
    near = cv2.dilate(table_mask.astype(np.uint8), np.ones((9, 9), np.uint8)).astype(bool)
    lab = labels[low & near]
    cnt = np.bincount(lab, minlength=R + 1)[: R + 1]
    out = cnt >= 3
    out[0] = False
    return out


def hovering_regions(labels: np.ndarray, points: np.ndarray, height: np.ndarray, table_mask: np.ndarray,
                     plane: Plane, K: np.ndarray, config: TableSettings, *, gap_m: float = 0.03,
                     fraction: float = 0.3, max_points: int = 800) -> np.ndarray:
    """Which labelled regions hang above visible table (a robot's fingers, an arm): not objects.

    The foot of a point of an object standing on the table is hidden under the object or lies on its own
    base; the feet of a hovering thing's points land on table pixels that are visible away from it. A region
    hovers when at least ``fraction`` of its points higher than ``rest_tolerance_m`` have their foot on a
    table pixel farther than ``gap_m`` (converted to pixels at the region's depth) from the region.

    Returns:
        (R + 1,) bool, index = label (entry 0 is False).
    """
    R = int(labels.max())
    out = np.zeros(R + 1, dtype=bool)
    if R == 0:
        return out
    H, W = labels.shape
    for i, sl in enumerate(ndimage.find_objects(labels), start=1):
        if sl is None:
            continue
        reg = labels[sl] == i
        hs = height[sl]
        with np.errstate(invalid="ignore"):
            high = reg & np.isfinite(hs) & (hs > config.rest_tolerance_m)
        vs, us = np.nonzero(high)
        if len(vs) < 10:
            continue
        if len(vs) > max_points:
            pick = np.linspace(0, len(vs) - 1, max_points).astype(np.int64)
            vs, us = vs[pick], us[pick]
        vs, us = vs + sl[0].start, us + sl[1].start
        pts = points[vs, us]
        uv = foot_pixels(pts, plane.normal, plane.offset, K)
        ok = np.isfinite(uv).all(axis=1)
        if not ok.any():
            continue
        fu = np.round(uv[ok, 0]).astype(np.int64)
        fv = np.round(uv[ok, 1]).astype(np.int64)
        inside = (fu >= 0) & (fu < W) & (fv >= 0) & (fv < H)
        fu, fv = fu[inside], fv[inside]
        if len(fu) == 0:
            continue
        z = float(np.median(pts[:, 2]))
        m = int(np.clip(np.ceil(gap_m * float(K[0, 0]) / max(z, 1e-3)), 2, max(H, W)))
        y0, x0 = max(0, sl[0].start - m), max(0, sl[1].start - m)
        y1, x1 = min(H, sl[0].stop + m), min(W, sl[1].stop + m)
        near = np.zeros((H, W), dtype=bool)
        roi = (labels[y0:y1, x0:x1] == i).astype(np.uint8)
        near[y0:y1, x0:x1] = cv2.dilate(roi, cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * m + 1, 2 * m + 1)),
                                        borderType=cv2.BORDER_CONSTANT, borderValue=0).astype(bool)
        gap = table_mask[fv, fu] & ~near[fv, fu]
        out[i] = float(gap.sum()) >= fraction * len(vs)
    return out
