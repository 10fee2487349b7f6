"""IoU, Hungarian matching and the OSD/OCID overlap / boundary measures against independent references."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from sklearn.metrics import jaccard_score

from rtg.detect import boundary_prf, iou_matrix, mask_iou, masks_from_labels, match_masks, overlap_prf
from rtg.errors import InputError


def _random_masks(rng, n, shape=(40, 50)):
    out = []
    for _ in range(n):
        m = np.zeros(shape, dtype=bool)
        y, x = rng.integers(0, shape[0] - 10), rng.integers(0, shape[1] - 10)
        h, w = rng.integers(4, 15, size=2)
        m[y : y + h, x : x + w] = True
        out.append(m)
    return out


def test_iou_matches_sklearn_jaccard():
    rng = np.random.default_rng(0)
    for _ in range(20):
        a, b = rng.random((2, 30, 30)) < rng.uniform(0.1, 0.6)
        assert mask_iou(a, b) == pytest.approx(jaccard_score(a.ravel(), b.ravel()), abs=1e-12)
    assert mask_iou(np.zeros((3, 3), bool), np.zeros((3, 3), bool)) == 0.0
    with pytest.raises(InputError):
        mask_iou(np.zeros((3, 3)), np.zeros((3, 4)))


@pytest.mark.parametrize("seed", range(5))
def test_hungarian_matching_is_the_best_permutation(seed):
    rng = np.random.default_rng(seed)
    pred, gt = _random_masks(rng, 4), _random_masks(rng, 3)
    m = iou_matrix(pred, gt)
    for i, j in itertools.product(range(4), range(3)):
        assert m[i, j] == pytest.approx(mask_iou(pred[i], gt[j]))
    best = max(sum(m[p[j], j] for j in range(3)) for p in itertools.permutations(range(4), 3))
    match = match_masks(pred, gt, min_iou=-1.0)
    assert match.ious.sum() == pytest.approx(best)
    assert len(match.unmatched_pred) == 1 and match.unmatched_gt == ()


def test_overlap_prf_by_hand():
    gt = [np.zeros((10, 10), bool), np.zeros((10, 10), bool)]
    gt[0][0:4, 0:5] = True  # 20 px
    gt[1][6:10, 5:10] = True  # 20 px
    pred = [np.zeros((10, 10), bool), np.zeros((10, 10), bool), np.zeros((10, 10), bool)]
    pred[0][0:4, 0:4] = True  # 16 px, all inside gt 0
    pred[1][6:10, 5:10] = True  # exact gt 1
    pred[2][5, :] = True  # 10 px false positive
    r = overlap_prf(pred, gt)
    assert r.precision == pytest.approx((16 + 20) / (16 + 20 + 10))
    assert r.recall == pytest.approx((16 + 20) / 40)
    assert r.f == pytest.approx(2 * r.precision * r.recall / (r.precision + r.recall))
    assert r.f_at_75 == 1.0  # F of pair 0 is 2*1*0.8/1.8 = 0.889
    perfect = overlap_prf(gt, gt)
    assert (perfect.precision, perfect.recall, perfect.f) == (1.0, 1.0, 1.0)
    none = overlap_prf([], gt)
    assert none.f == 0.0 and none.f_at_75 == 0.0
    assert overlap_prf([], []).f == 1.0


def test_boundary_prf_tolerance():
    gt = np.zeros((40, 40), bool)
    gt[10:30, 10:30] = True
    shifted = np.roll(gt, 1, axis=1)
    far = np.roll(gt, 6, axis=1)
    assert boundary_prf([gt], [gt]).f == 1.0
    assert boundary_prf([shifted], [gt], tolerance_px=2).f == 1.0
    b = boundary_prf([far], [gt], tolerance_px=2)
    assert 0.2 < b.f < 0.8


def test_masks_from_labels():
    seg = np.full((5, 5), -1, np.int32)
    seg[0, 0] = 3
    seg[1:3, 1:3] = 0
    ids, masks = masks_from_labels(seg, min_px=2)
    assert ids == [0]
    assert masks[0].sum() == 4
    with pytest.raises(InputError):
        masks_from_labels(seg.astype(float))
