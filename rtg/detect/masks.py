"""Small mask and region helpers of object discovery: structuring elements, bounding boxes, flying pixels,
filling and merging labelled regions, chromaticity features and a two-cluster k-means."""

from __future__ import annotations

import cv2
import numpy as np
from scipy import ndimage

from rtg.detect.table import TableEstimate

__all__ = ["STACKED_PART_FRACTION", "disk", "mask_bbox", "flying_pixels", "fill_nearest", "merge_small",
           "merge_enclosed", "view_angle_deg", "chroma_features", "two_means"]

STACKED_PART_FRACTION = 0.4  # see GrabCutDiscovery._split_color


def disk(radius: int) -> np.ndarray:
    return cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * radius + 1, 2 * radius + 1))


def mask_bbox(mask: np.ndarray) -> tuple[int, int, int, int] | None:
    """(x0, y0, x1, y1) of the mask's pixels (x1, y1 exclusive); None for an empty mask."""
    rows = np.flatnonzero(mask.any(axis=1))
    cols = np.flatnonzero(mask.any(axis=0))
    if len(rows) == 0 or len(cols) == 0:
        return None
    return int(cols[0]), int(rows[0]), int(cols[-1]) + 1, int(rows[-1]) + 1


def flying_pixels(depth: np.ndarray, valid: np.ndarray, jump_m: float, jump_rel: float) -> np.ndarray:
    """(H, W) bool: valid pixels with both a nearer and a farther 3×3 neighbour beyond the step threshold.

    Such a pixel lies between two surfaces (a *flying pixel* at an occluding contour, where the sensor mixes
    foreground and background); a true contour pixel has a big step on one side only.
    """
    z = np.where(valid, depth, np.float32(np.nan)).astype(np.float32)
    k = np.ones((3, 3), np.uint8)
    zmin = cv2.erode(np.where(valid, z, np.float32(np.inf)), k, borderType=cv2.BORDER_REPLICATE)
    zmax = cv2.dilate(np.where(valid, z, np.float32(-np.inf)), k, borderType=cv2.BORDER_REPLICATE)
    thr = np.maximum(jump_m, jump_rel * np.nan_to_num(z, nan=0.0))
    with np.errstate(invalid="ignore"):
        return valid & (z - zmin > thr) & (zmax - z > thr)


def fill_nearest(labels: np.ndarray, region: np.ndarray) -> np.ndarray:
    """Give every unlabelled pixel of ``region`` the label of the nearest labelled pixel."""
    known = labels > 0
    if not known.any():
        return labels
    todo = region & ~known
    if not todo.any():
        return labels
    _, (ri, ci) = ndimage.distance_transform_edt(~known, return_indices=True)
    out = labels.copy()
    out[todo] = labels[ri[todo], ci[todo]]
    return out


def merge_small(labels: np.ndarray, region: np.ndarray, min_px: int) -> np.ndarray:
    """Relabel fragments smaller than ``min_px`` to their nearest larger neighbour; labels renumbered 1..n."""
    ids, counts = np.unique(labels[labels > 0], return_counts=True)
    keep = ids[counts >= min_px]
    if len(keep) == 0:
        keep = ids[np.argmax(counts) : np.argmax(counts) + 1]
    out = np.zeros_like(labels)
    for new, i in enumerate(keep, start=1):
        out[labels == i] = new
    return fill_nearest(out, region)


def view_angle_deg(table: TableEstimate, K: np.ndarray) -> float:
    """Angle between the table's normal and the ray to the centre of its visible top, degrees."""
    vs, us = np.nonzero(table.mask)
    if len(us) == 0:
        return 0.0
    ray = np.array([(us.mean() - K[0, 2]) / K[0, 0], (vs.mean() - K[1, 2]) / K[1, 1], 1.0])
    c = abs(float(ray @ table.plane.normal)) / float(np.linalg.norm(ray))
    return float(np.degrees(np.arccos(min(1.0, c))))


def merge_enclosed(parts: list[np.ndarray], depth: np.ndarray | None = None) -> list[np.ndarray]:
    """Merge every part that another part encloses in the image and that lies behind it (a cup's inside,
    cut off by its rim); ``depth``: (h, w) float metres of the same crop (None: no depth condition)."""
    if len(parts) < 2:
        return parts
    parts = sorted(parts, key=lambda p: -int(p.sum()))

    def zmed(m: np.ndarray) -> float:
        if depth is None:
            return 0.0
        z = depth[m]
        z = z[np.isfinite(z)]
        return float(np.median(z)) if len(z) else float("nan")

    out: list[np.ndarray] = []
    for p in parts:
        for q in out:
            closed = cv2.morphologyEx(q.astype(np.uint8), cv2.MORPH_CLOSE, disk(2)).astype(bool)
            if not (p & ~ndimage.binary_fill_holes(closed)).any() and not zmed(p) < zmed(q):
                q |= p
                break
        else:
            out.append(p.copy())
    return out


def chroma_features(lab: np.ndarray) -> np.ndarray:
    """(N, 3) uint8 Lab (OpenCV scale) -> (N, 2) float: unit hue vector × min(chroma, 40)."""
    ab = lab[:, 1:3].astype(np.float64) - 128.0
    c = np.linalg.norm(ab, axis=1, keepdims=True)
    return ab / np.maximum(c, 1e-6) * np.minimum(c, 40.0)


def two_means(x: np.ndarray, iterations: int = 12) -> tuple[np.ndarray, np.ndarray]:
    """Deterministic 2-means on (N, d) features.

    Initialisation: the median, and the point at the 98th percentile of distance from it (robust to a few
    outlying pixels). Returns (labels (N,) int64 in {0, 1}, centres (2, d)).
    """
    c0 = np.median(x, axis=0)
    d0 = np.linalg.norm(x - c0, axis=1)
    c1 = x[np.argsort(d0)[min(len(x) - 1, int(0.98 * len(x)))]]
    centres = np.stack([c0, c1]).astype(np.float64)
    lab = np.full(len(x), -1, dtype=np.int64)
    for _ in range(iterations):
        d = np.linalg.norm(x[:, None, :] - centres[None], axis=2)
        new = np.argmin(d, axis=1)
        if np.array_equal(new, lab):
            break
        lab = new
        for k in range(2):
            if np.any(lab == k):
                centres[k] = x[lab == k].mean(axis=0)
    return lab, centres
