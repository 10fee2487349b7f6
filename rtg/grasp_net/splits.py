"""Seeded train/validation splits of a grasp dataset: image-wise, pose-wise and object-wise.

* ``image_wise``: datapoints at random (Dex-Net 2.0's meaning: every datapoint is one grasp image).
* ``pose_wise``: whole (object, stable pose) groups go to one side.
* ``object_wise``: whole objects go to one side (the hardest, "novel object" split).
"""

from __future__ import annotations

import numpy as np

from rtg.errors import ConfigError

__all__ = ["compute_split", "compute_splits"]


def _group_split(groups: np.ndarray, val_fraction: float, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    uniq, inverse = np.unique(groups, axis=0, return_inverse=True)
    inverse = inverse.reshape(-1)
    n_groups = len(uniq)
    if n_groups == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    n_val = int(round(val_fraction * n_groups))
    if n_groups >= 2:
        n_val = min(max(n_val, 1), n_groups - 1)
    order = rng.permutation(n_groups)
    is_val_group = np.zeros(n_groups, bool)
    is_val_group[order[:n_val]] = True
    is_val = is_val_group[inverse]
    idx = np.arange(len(groups), dtype=np.int64)
    return idx[~is_val], idx[is_val]


def compute_split(
    name: str,
    object_labels: np.ndarray,
    pose_labels: np.ndarray,
    *,
    val_fraction: float = 0.2,
    seed: int = 0,
) -> tuple[np.ndarray, np.ndarray]:
    """One split of N datapoints.

    Args:
        name: ``"image_wise"``, ``"pose_wise"`` or ``"object_wise"``.
        object_labels: (N,) int, object id per datapoint.
        pose_labels: (N,) int, stable-pose id per datapoint (grouped together with the object id).
        val_fraction: fraction of datapoints (image-wise) or of groups (pose/object-wise) held out, in (0, 1).
        seed: the split is a function of the labels and this seed only.

    Returns:
        (train_indices, val_indices): sorted (M,) int64 arrays that partition ``range(N)``.
    """
    if not 0.0 < val_fraction < 1.0:
        raise ConfigError(f"val_fraction: expected a number in (0, 1), found {val_fraction!r}")
    object_labels = np.asarray(object_labels).reshape(-1)
    pose_labels = np.asarray(pose_labels).reshape(-1)
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), sum(map(ord, name))]))
    n = len(object_labels)
    if name == "image_wise":
        return _group_split(np.arange(n), val_fraction, rng)
    if name == "pose_wise":
        return _group_split(np.stack([object_labels, pose_labels], axis=1), val_fraction, rng)
    if name == "object_wise":
        return _group_split(object_labels, val_fraction, rng)
    raise ConfigError(f"split name: expected image_wise, pose_wise or object_wise, found {name!r}")


def compute_splits(
    object_labels: np.ndarray, pose_labels: np.ndarray, *, val_fraction: float = 0.2, seed: int = 0
) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """All three splits (see :func:`compute_split`) keyed by name."""
    return {
        name: compute_split(name, object_labels, pose_labels, val_fraction=val_fraction, seed=seed)
        for name in ("image_wise", "pose_wise", "object_wise")
    }
