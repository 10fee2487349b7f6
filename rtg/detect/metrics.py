"""Scoring object discovery against ground-truth masks.

* :func:`mask_iou`, :func:`iou_matrix`: intersection over union.
* :func:`match_masks`: one-to-one assignment of predictions to ground-truth objects maximising the total IoU
  (Hungarian method, :func:`scipy.optimize.linear_sum_assignment`).
* :func:`overlap_prf`, :func:`boundary_prf`: the overlap and boundary precision / recall / F-measure of the
  OSD / OCID unseen-object-segmentation protocol (Xie et al., "Unseen Object Instance Segmentation for
  Robotic Environments", 2021): each prediction–object pair gets an F-measure, the Hungarian method matches
  them on F, and precision = Σ matched true positives / Σ predicted pixels, recall = Σ matched true
  positives / Σ ground-truth pixels. ``f_at_75`` is the fraction of objects whose matched F ≥ 0.75.

Masks are (H, W) bool arrays, all of one shape; a label image converts with :func:`masks_from_labels`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np
from scipy.optimize import linear_sum_assignment

from rtg.errors import InputError

__all__ = [
    "mask_iou",
    "iou_matrix",
    "Matching",
    "match_masks",
    "PRF",
    "overlap_prf",
    "boundary_prf",
    "masks_from_labels",
]


def _stack(masks: Sequence[np.ndarray] | np.ndarray, name: str, shape: tuple[int, int] | None = None) -> np.ndarray:
    if isinstance(masks, np.ndarray) and masks.ndim == 3:
        arr = masks.astype(bool)
    else:
        masks = list(masks)
        if not masks:
            if shape is None:
                return np.zeros((0, 0, 0), dtype=bool)
            return np.zeros((0,) + tuple(shape), dtype=bool)
        arr = np.stack([np.asarray(m) for m in masks]).astype(bool)
    if arr.ndim != 3:
        raise InputError(f"{name}: expected a sequence of (H, W) masks, found stacked shape {arr.shape}")
    if shape is not None and len(arr) and arr.shape[1:] != tuple(shape):
        raise InputError(f"{name}: expected masks of shape {tuple(shape)}, found {arr.shape[1:]}")
    return arr


def _pair(pred, gt) -> tuple[np.ndarray, np.ndarray]:
    g = _stack(gt, "gt")
    shape = g.shape[1:] if len(g) else None
    p = _stack(pred, "pred", shape)
    if not len(g) and len(p):
        g = np.zeros((0,) + p.shape[1:], dtype=bool)
    return p, g


def mask_iou(a: np.ndarray, b: np.ndarray) -> float:
    """IoU of two (H, W) masks; 0 when both are empty.

    Raises:
        InputError: the shapes differ.
    """
    a = np.asarray(a, dtype=bool)
    b = np.asarray(b, dtype=bool)
    if a.shape != b.shape:
        raise InputError(f"mask_iou: masks must have one shape, found {a.shape} and {b.shape}")
    union = np.logical_or(a, b).sum()
    return float(np.logical_and(a, b).sum() / union) if union else 0.0


def _intersections(p: np.ndarray, g: np.ndarray) -> np.ndarray:
    pf = p.reshape(len(p), -1).astype(np.float32)
    gf = g.reshape(len(g), -1).astype(np.float32)
    return np.rint(pf @ gf.T).astype(np.int64)


def iou_matrix(pred: Sequence[np.ndarray], gt: Sequence[np.ndarray]) -> np.ndarray:
    """(P, G) float64 IoU of every prediction with every ground-truth mask."""
    p, g = _pair(pred, gt)
    if not len(p) or not len(g):
        return np.zeros((len(p), len(g)))
    inter = _intersections(p, g)
    ap = p.reshape(len(p), -1).sum(axis=1)[:, None]
    ag = g.reshape(len(g), -1).sum(axis=1)[None, :]
    union = ap + ag - inter
    return np.where(union > 0, inter / np.maximum(union, 1), 0.0)


@dataclass(frozen=True)
class Matching:
    """A one-to-one assignment of predictions to ground-truth objects.

    Attributes:
        pairs: (M, 2) int64 rows (prediction index, ground-truth index).
        ious: (M,) float64 IoU of each pair.
        unmatched_pred: prediction indices without a partner.
        unmatched_gt: ground-truth indices without a partner.
    """

    pairs: np.ndarray
    ious: np.ndarray
    unmatched_pred: tuple[int, ...]
    unmatched_gt: tuple[int, ...]

    def gt_iou(self, n_gt: int) -> np.ndarray:
        """(n_gt,) IoU of each ground-truth object's partner, 0 for an unmatched one."""
        out = np.zeros(n_gt)
        out[self.pairs[:, 1]] = self.ious
        return out

    def pred_for(self, gt_index: int) -> int | None:
        """The prediction matched to ground-truth object ``gt_index``, or None."""
        hit = np.flatnonzero(self.pairs[:, 1] == gt_index)
        return int(self.pairs[hit[0], 0]) if len(hit) else None


def match_masks(pred: Sequence[np.ndarray], gt: Sequence[np.ndarray], *, min_iou: float = 0.0) -> Matching:
    """Hungarian matching of predictions to ground truth maximising the summed IoU.

    Args:
        pred: P masks (H, W) bool.
        gt: G masks (H, W) bool.
        min_iou: pairs with IoU ≤ this are dropped from the assignment (0 drops non-overlapping pairs).
    """
    m = iou_matrix(pred, gt)
    P, G = m.shape
    if P and G:
        r, c = linear_sum_assignment(-m)
        keep = m[r, c] > min_iou
        r, c = r[keep], c[keep]
    else:
        r = c = np.zeros(0, dtype=np.int64)
    pairs = np.stack([r, c], axis=1).astype(np.int64) if len(r) else np.zeros((0, 2), dtype=np.int64)
    return Matching(
        pairs=pairs,
        ious=m[r, c] if len(r) else np.zeros(0),
        unmatched_pred=tuple(sorted(set(range(P)) - {int(i) for i in r})),
        unmatched_gt=tuple(sorted(set(range(G)) - {int(j) for j in c})),
    )


@dataclass(frozen=True)
class PRF:
    """Precision, recall and F-measure of one image (OSD / OCID protocol).

    Attributes:
        precision, recall, f: in [0, 1].
        f_at_75: fraction of ground-truth objects whose matched pair has F ≥ 0.75 (nan without objects).
        n_pred, n_gt: number of predictions and of ground-truth objects.
    """

    precision: float
    recall: float
    f: float
    f_at_75: float
    n_pred: int
    n_gt: int


def _prf_from(tp: np.ndarray, n_pred_px: np.ndarray, n_gt_px: np.ndarray) -> PRF:
    P, G = tp.shape
    if P == 0 or G == 0:
        prec = 1.0 if (P == 0 and G == 0) else 0.0
        return PRF(prec, prec, prec, float("nan") if G == 0 else 0.0, P, G)
    with np.errstate(invalid="ignore", divide="ignore"):
        pr = tp / np.maximum(n_pred_px[:, None], 1)
        rc = tp / np.maximum(n_gt_px[None, :], 1)
        fm = np.where(pr + rc > 0, 2 * pr * rc / np.maximum(pr + rc, 1e-12), 0.0)
    r, c = linear_sum_assignment(-fm)
    tps = float(tp[r, c].sum())
    precision = tps / max(float(n_pred_px.sum()), 1.0)
    recall = tps / max(float(n_gt_px.sum()), 1.0)
    f = 2 * precision * recall / (precision + recall) if precision + recall > 0 else 0.0
    f_gt = np.zeros(G)
    f_gt[c] = fm[r, c]
    return PRF(precision, recall, f, float(np.mean(f_gt >= 0.75)), P, G)


def overlap_prf(pred: Sequence[np.ndarray], gt: Sequence[np.ndarray]) -> PRF:
    """Overlap precision / recall / F (OSD / OCID protocol) of one image."""
    p, g = _pair(pred, gt)
    if not len(p) or not len(g):
        return _prf_from(np.zeros((len(p), len(g))), np.zeros(len(p)), np.zeros(len(g)))
    tp = _intersections(p, g).astype(np.float64)
    return _prf_from(tp, p.reshape(len(p), -1).sum(axis=1), g.reshape(len(g), -1).sum(axis=1))


def _boundary(mask: np.ndarray) -> np.ndarray:
    m = mask.astype(np.uint8)
    return (m - cv2.erode(m, np.ones((3, 3), np.uint8), borderType=cv2.BORDER_CONSTANT, borderValue=0)).astype(bool)


def boundary_prf(pred: Sequence[np.ndarray], gt: Sequence[np.ndarray], *, tolerance_px: int = 2) -> PRF:
    """Boundary precision / recall / F (OSD / OCID protocol) of one image.

    A predicted boundary pixel is a true positive of a pair when a ground-truth boundary pixel lies within
    ``tolerance_px`` (a square window), and vice versa; the F matrix over pairs is matched as in
    :func:`overlap_prf`.
    """
    p, g = _pair(pred, gt)
    if not len(p) or not len(g):
        return _prf_from(np.zeros((len(p), len(g))), np.zeros(len(p)), np.zeros(len(g)))
    k = np.ones((2 * tolerance_px + 1, 2 * tolerance_px + 1), np.uint8)
    pb = np.stack([_boundary(m) for m in p])
    gb = np.stack([_boundary(m) for m in g])
    pd = np.stack([cv2.dilate(b.astype(np.uint8), k).astype(bool) for b in pb])
    gd = np.stack([cv2.dilate(b.astype(np.uint8), k).astype(bool) for b in gb])
    tp_p = _intersections(pb, gd).astype(np.float64)  # predicted boundary pixels near gt boundary
    tp_g = _intersections(pd, gb).astype(np.float64)  # gt boundary pixels near predicted boundary
    n_p = pb.reshape(len(pb), -1).sum(axis=1).astype(np.float64)
    n_g = gb.reshape(len(gb), -1).sum(axis=1).astype(np.float64)
    pr = tp_p / np.maximum(n_p[:, None], 1)
    rc = tp_g / np.maximum(n_g[None, :], 1)
    fm = np.where(pr + rc > 0, 2 * pr * rc / np.maximum(pr + rc, 1e-12), 0.0)
    r, c = linear_sum_assignment(-fm)
    precision = float(tp_p[r, c].sum() / max(n_p.sum(), 1.0))
    recall = float(tp_g[r, c].sum() / max(n_g.sum(), 1.0))
    f = 2 * precision * recall / (precision + recall) if precision + recall > 0 else 0.0
    f_gt = np.zeros(len(g))
    f_gt[c] = fm[r, c]
    return PRF(precision, recall, f, float(np.mean(f_gt >= 0.75)), len(p), len(g))


def masks_from_labels(
    labels: np.ndarray, *, ignore: Sequence[int] = (-1,), min_px: int = 1
) -> tuple[list[int], list[np.ndarray]]:
    """Split a label image into one mask per label.

    Args:
        labels: (H, W) int label image (e.g. ``Observation.seg``).
        ignore: labels that are background.
        min_px: labels with fewer pixels are left out.

    Returns:
        (ids, masks): the labels kept, ascending, and their (H, W) bool masks.
    """
    lab = np.asarray(labels)
    if lab.ndim != 2 or not np.issubdtype(lab.dtype, np.integer):
        raise InputError(f"labels: expected an (H, W) integer label image, found shape {lab.shape}, dtype {lab.dtype}")
    ids, counts = np.unique(lab, return_counts=True)
    keep = [int(i) for i, n in zip(ids, counts) if int(i) not in set(ignore) and n >= min_px]
    return keep, [lab == i for i in keep]
