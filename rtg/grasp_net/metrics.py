"""Binary classification metrics for grasp-quality predictions (no scikit-learn at run time)."""

from __future__ import annotations

import numpy as np

__all__ = ["roc_auc", "roc_curve", "binary_metrics"]


def _average_ranks(x: np.ndarray) -> np.ndarray:
    """1-based ranks of x, ties sharing the mean of their ranks."""
    order = np.argsort(x, kind="mergesort")
    xs = x[order]
    starts = np.flatnonzero(np.r_[True, xs[1:] != xs[:-1]])
    ends = np.r_[starts[1:], len(xs)]
    avg = (starts + ends + 1) / 2.0  # mean of ranks starts+1 … ends
    ranks = np.empty(len(x), dtype=np.float64)
    ranks[order] = np.repeat(avg, ends - starts)
    return ranks


def roc_auc(labels: np.ndarray, scores: np.ndarray) -> float:
    """Area under the ROC curve by the Mann–Whitney rank statistic (ties count one half).

    Args:
        labels: (N,) {0, 1}.
        scores: (N,) float, higher = more likely positive.

    Returns:
        AUC in [0, 1]; NaN when only one class is present.
    """
    labels = np.asarray(labels).astype(bool).reshape(-1)
    scores = np.asarray(scores, dtype=np.float64).reshape(-1)
    n_pos = int(labels.sum())
    n_neg = len(labels) - n_pos
    if n_pos == 0 or n_neg == 0:
        return float("nan")
    r = _average_ranks(scores)
    return float((r[labels].sum() - n_pos * (n_pos + 1) / 2.0) / (n_pos * n_neg))


def roc_curve(labels: np.ndarray, scores: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(false positive rate, true positive rate), each (K,) from (0, 0) to (1, 1), one point per distinct score."""
    labels = np.asarray(labels).astype(bool).reshape(-1)
    scores = np.asarray(scores, dtype=np.float64).reshape(-1)
    order = np.argsort(-scores, kind="mergesort")
    s, y = scores[order], labels[order]
    last = np.r_[np.flatnonzero(s[1:] != s[:-1]), len(s) - 1]
    tp = np.cumsum(y)[last]
    fp = np.cumsum(~y)[last]
    n_pos, n_neg = max(int(y.sum()), 1), max(int((~y).sum()), 1)
    return np.r_[0.0, fp / n_neg], np.r_[0.0, tp / n_pos]


def binary_metrics(labels: np.ndarray, probs: np.ndarray, threshold: float = 0.5) -> dict[str, float | int]:
    """Accuracy, precision, recall, AUC, the all-negative baseline accuracy and the confusion counts.

    Args:
        labels: (N,) {0, 1} ground truth.
        probs: (N,) predicted success probability.
        threshold: predicted positive when prob > threshold.

    Returns:
        ``accuracy``, ``precision`` (0 when nothing is predicted positive), ``recall`` (0 without positives),
        ``auc`` (NaN with one class), ``baseline_accuracy`` (fraction of negatives), ``positive_rate``,
        ``tn``, ``fp``, ``fn``, ``tp``, ``n``.
    """
    y = np.asarray(labels).astype(bool).reshape(-1)
    p = np.asarray(probs, dtype=np.float64).reshape(-1)
    pred = p > threshold
    tp = int(np.sum(pred & y))
    fp = int(np.sum(pred & ~y))
    fn = int(np.sum(~pred & y))
    tn = int(np.sum(~pred & ~y))
    n = len(y)
    return {
        "n": n,
        "accuracy": (tp + tn) / n if n else float("nan"),
        "precision": tp / (tp + fp) if tp + fp else 0.0,
        "recall": tp / (tp + fn) if tp + fn else 0.0,
        "auc": roc_auc(y, p),
        "baseline_accuracy": (tn + fp) / n if n else float("nan"),
        "positive_rate": (tp + fn) / n if n else float("nan"),
        "tn": tn,
        "fp": fp,
        "fn": fn,
        "tp": tp,
    }
