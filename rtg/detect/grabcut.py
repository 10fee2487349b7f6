"""GrabCut refinement of discovery's candidate regions, and the :class:`~rtg.detect.Detection` of each mask.

Per region a trimap on a cropped ROI — sure foreground the region's core, probable foreground the region,
probable background a ring around it, sure background the rest — is refined by ``cv2.grabCut`` (seeded through
``cv2.setRNGSeed`` from the caller's generator); pixels claimed by two refined masks go to the nearer seed region.
Without a colour image GrabCut runs on :func:`geometry_image` (surface normals and height above the table).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import cv2
import numpy as np
from scipy import ndimage

from rtg.colors import dominant_color_name
from rtg.detect.geometry import Plane, surface_normals
from rtg.detect.masks import disk, mask_bbox
from rtg.detect.types import Detection
from rtg.errors import DetectionError

if TYPE_CHECKING:
    from rtg.detect.discovery_config import DiscoveryConfig

__all__ = ["geometry_image", "refine_all", "refine_one", "describe", "relabel"]


def geometry_image(cfg: DiscoveryConfig, points: np.ndarray, height: np.ndarray) -> np.ndarray:
    """(H, W, 3) uint8 image for GrabCut without colour: normal x, normal y, height above the table."""
    n = surface_normals(points)
    img = np.empty(height.shape + (3,), dtype=np.uint8)
    img[..., 0] = np.clip((n[..., 0] + 1.0) * 127.5, 0, 255).astype(np.uint8)
    img[..., 1] = np.clip((n[..., 1] + 1.0) * 127.5, 0, 255).astype(np.uint8)
    h = np.clip(np.nan_to_num(height, nan=0.0) / cfg.normal_image_height_m, 0.0, 1.0)
    img[..., 2] = (np.sqrt(h) * 255.0).astype(np.uint8)  # sqrt: a few mm above the table stand out
    return img

def refine_all(
    cfg: DiscoveryConfig,
    image: np.ndarray,
    labels: np.ndarray,
    height: np.ndarray,
    valid: np.ndarray,
    rng: np.random.Generator,
) -> tuple[list[np.ndarray], list[float]]:
    n_regions = int(labels.max())
    seeds = rng.integers(0, 2**31 - 1, size=n_regions)
    masks, scores = [], []
    claims = np.zeros(labels.shape, dtype=np.int32)
    for i in range(1, n_regions + 1):
        m = refine_one(cfg, image, labels, i, height, valid, int(seeds[i - 1]))
        seedmask = labels == i
        inter = np.logical_and(m, seedmask).sum()
        union = np.logical_or(m, seedmask).sum()
        masks.append(m)
        scores.append(float(inter / union) if union else 0.0)
        claims += m
    if (claims > 1).any():
        _, (ri, ci) = ndimage.distance_transform_edt(labels == 0, return_indices=True)
        owner = labels[ri, ci]
        conflict = claims > 1
        for i, m in enumerate(masks, start=1):
            m[conflict & (owner != i)] = False
    return masks, scores

def refine_one(
    cfg: DiscoveryConfig,
    image: np.ndarray,
    labels: np.ndarray,
    i: int,
    height: np.ndarray,
    valid: np.ndarray,
    cv_seed: int,
) -> np.ndarray:
    H, W = labels.shape
    region_full = labels == i
    box = mask_bbox(region_full)
    if box is None:
        return region_full
    x0, y0, x1, y1 = box
    m = max(cfg.margin_px, int(round(cfg.margin_frac * max(x1 - x0, y1 - y0))), cfg.ring_px + 2)
    X0, Y0, X1, Y1 = max(0, x0 - m), max(0, y0 - m), min(W, x1 + m), min(H, y1 + m)
    sl = (slice(Y0, Y1), slice(X0, X1))
    region = region_full[sl]
    others = (labels[sl] > 0) & ~region
    dist_out = cv2.distanceTransform((~region).astype(np.uint8), cv2.DIST_L2, 3)
    dist_in = cv2.distanceTransform(region.astype(np.uint8), cv2.DIST_L2, 3)
    core = dist_in > cfg.core_erode_px
    if not core.any():
        core = dist_in >= 0.5 * dist_in.max()
    tri = np.full(region.shape, cv2.GC_BGD, dtype=np.uint8)
    tri[dist_out <= cfg.ring_px] = cv2.GC_PR_BGD
    if cfg.table_background_m is not None:
        with np.errstate(invalid="ignore"):
            table = valid[sl] & (height[sl] < cfg.table_background_m)
        tri[table & (dist_out > cfg.table_background_gap_px)] = cv2.GC_BGD
    tri[others] = cv2.GC_BGD
    tri[region] = cv2.GC_PR_FGD
    tri[core] = cv2.GC_FGD
    sure_bg = tri == cv2.GC_BGD
    if not sure_bg.any() and not (tri == cv2.GC_PR_BGD).any():
        out = np.zeros((H, W), dtype=bool)
        out[sl] = region
        return out
    img = np.ascontiguousarray(image[sl])
    h, w = region.shape
    scale = min(1.0, cfg.grabcut_max_side / max(h, w))
    if scale < 1.0:
        size = (max(2, int(round(w * scale))), max(2, int(round(h * scale))))
        img_s = cv2.resize(img, size, interpolation=cv2.INTER_AREA)
        tri_s = cv2.resize(tri, size, interpolation=cv2.INTER_NEAREST)
    else:
        img_s, tri_s = img, tri.copy()
    has_fg = np.isin(tri_s, (cv2.GC_FGD, cv2.GC_PR_FGD)).any()
    has_bg = np.isin(tri_s, (cv2.GC_BGD, cv2.GC_PR_BGD)).any()
    if has_fg and has_bg:
        bgd = np.zeros((1, 65), np.float64)
        fgd = np.zeros((1, 65), np.float64)
        cv2.setRNGSeed(cv_seed)
        try:
            cv2.grabCut(img_s, tri_s, None, bgd, fgd, cfg.grabcut_iterations, cv2.GC_INIT_WITH_MASK)
            fg = np.isin(tri_s, (cv2.GC_FGD, cv2.GC_PR_FGD))
        except cv2.error:  # degenerate colour model (e.g. a constant ROI): keep the seed
            fg = np.isin(tri_s, (cv2.GC_FGD, cv2.GC_PR_FGD))
    else:
        fg = np.isin(tri_s, (cv2.GC_FGD, cv2.GC_PR_FGD))
    if scale < 1.0:
        fg = cv2.resize(fg.astype(np.float32), (w, h), interpolation=cv2.INTER_LINEAR) > 0.5
    fg = (fg | core) & ~sure_bg
    n, cc = cv2.connectedComponents(fg.astype(np.uint8), connectivity=8)
    if n > 2:
        keep = np.unique(cc[core & fg])
        fg = np.isin(cc, keep[keep > 0])
    fg = ndimage.binary_fill_holes(fg) & ~(others)
    out = np.zeros((H, W), dtype=bool)
    out[sl] = fg
    return out

def describe(
    cfg: DiscoveryConfig,
    mask: np.ndarray,
    score: float,
    rgb: np.ndarray | None,
    points: np.ndarray,
    height: np.ndarray,
    valid: np.ndarray,
    K: np.ndarray,
    plane: Plane,
) -> Detection:
    bbox = mask_bbox(mask)
    if bbox is None:
        raise DetectionError("internal: an empty mask cannot be described")
    x0, y0, x1, y1 = bbox
    sl = (slice(y0, y1), slice(x0, x1))
    mask_c = mask[sl]
    vs, us = np.nonzero(mask_c)
    area = int(len(us))
    mv = mask_c & valid[sl]
    valid_frac = float(mv.sum()) / area
    pts = points[sl][mv].astype(np.float64)
    hts = height[sl][mv].astype(np.float64)
    if len(pts):
        centroid = np.median(pts, axis=0)
        z = pts[:, 2]
        area_m2 = float(np.sum(z * z) / (K[0, 0] * K[1, 1]) * (area / len(pts)))
        top = float(np.percentile(hts, 98))
        body = pts[hts > 0.5 * cfg.min_height_m]
        if len(body) < 3:
            body = pts
        e1 = np.cross(plane.normal, [1.0, 0.0, 0.0])
        if np.linalg.norm(e1) < 1e-6:
            e1 = np.cross(plane.normal, [0.0, 1.0, 0.0])
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(plane.normal, e1)
        xy = np.stack([body @ e1, body @ e2], axis=1)
        xy -= xy.mean(axis=0)
        if len(xy) >= 3:
            _, _, vt = np.linalg.svd(xy, full_matrices=False)
            proj = xy @ vt.T
            ext = np.percentile(proj, 99, axis=0) - np.percentile(proj, 1, axis=0)
        else:
            ext = np.zeros(2)
        size = np.array([max(ext), min(ext), max(top, 0.0)], dtype=np.float64)
    else:
        centroid = np.full(3, np.nan)
        area_m2, top, size = float("nan"), float("nan"), np.full(3, np.nan)
    mean_rgb = None
    color = None
    if rgb is not None:
        inner = cv2.erode(mask_c.astype(np.uint8), disk(2), borderType=cv2.BORDER_CONSTANT, borderValue=0)
        inner = inner.astype(bool) if inner.sum() >= 10 else mask_c
        px = rgb[sl][inner]
        mean_rgb = px.mean(axis=0) / 255.0
        color = dominant_color_name(px)
    return Detection(
        mask=mask,
        bbox=bbox,
        score=float(score) * valid_frac,
        centroid_px=(float(us.mean()) + x0, float(vs.mean()) + y0),
        centroid_cam=centroid,
        mean_rgb=mean_rgb,
        color=color,
        area_px=area,
        area_m2=area_m2,
        size_m=size,
        height_m=top,
    )


def relabel(d: Detection, label: int) -> Detection:
    from dataclasses import replace

    return replace(d, label=label)
