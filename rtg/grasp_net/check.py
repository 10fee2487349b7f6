"""``rtg dataset check``: a summary of an HDF5 grasp dataset (fields, shapes, NaN/Inf, label balance)."""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from rtg.grasp_net.dataset import GraspDatasetReader, labels_from_values
from rtg.grasp_net.format import LABEL_FIELDS

__all__ = ["dataset_report"]


def _balance(labels: np.ndarray) -> dict[str, Any]:
    n = int(len(labels))
    pos = int(labels.sum())
    return {"n": n, "positives": pos, "positive_rate": pos / n if n else float("nan")}


def dataset_report(path: str | os.PathLike[str]) -> dict[str, Any]:
    """Summarise a dataset without loading it whole.

    The file is opened with structural validation but without the NaN check, so a file with NaN still gets
    a report (the counts are in it).

    Returns:
        JSON-serialisable dict: ``path``, ``num_rows``, ``num_objects``, ``num_poses`` ((object, pose) pairs),
        ``num_images`` (these three None when their label fields are absent), ``split_used`` (None unless
        recorded), ``attrs`` (metric_thresh, gripper_width, seed, format_version, camera_intrinsics),
        ``fields`` (``{name: {shape, dtype, nan, inf}}``), ``labels`` (``{label field: balance}``, balance =
        ``{n, positives, positive_rate}``) and ``splits`` (``{name: {train: balance, val: balance}}`` for the
        default label ``robust_ferrari_canny``).
    """
    with GraspDatasetReader(path, check_values=False) as r:
        nonfinite = r.nonfinite_counts()
        n = r.num_rows
        fields = {}
        for name in r.fields:
            ds = r._dataset(name)
            nan, inf = nonfinite.get(name, (0, 0))
            fields[name] = {"shape": [n, *ds.shape[1:]], "dtype": ds.dtype.name, "nan": nan, "inf": inf}
        obj = r.read("object_labels") if "object_labels" in r.fields else None
        pose = r.read("pose_labels") if "pose_labels" in r.fields else None
        labels = {f: _balance(r.labels(f)) for f in LABEL_FIELDS if f in r.fields}
        main = labels_from_values(r.read("robust_ferrari_canny"), "robust_ferrari_canny", r.metric_thresh)
        splits = {}
        for name in r.split_names:
            train, val = r.split(name)
            splits[name] = {"train": _balance(main[train]), "val": _balance(main[val])}
        K = r.camera_intrinsics
        return {
            "path": str(r.path),
            "num_rows": n,
            "num_objects": None if obj is None else int(len(np.unique(obj))),
            "num_poses": None if obj is None or pose is None
            else int(len(np.unique(np.stack([obj, pose], 1), axis=0))) if n else 0,
            "num_images": int(len(np.unique(r.read("image_labels")))) if "image_labels" in r.fields else None,
            "split_used": r.split_used,
            "attrs": {
                "format_version": int(r.attrs["format_version"]),
                "metric_thresh": r.metric_thresh,
                "gripper_width": r.gripper_width,
                "seed": r.seed,
                "camera_intrinsics": [[None if np.isnan(x) else float(x) for x in row] for row in K],
            },
            "fields": fields,
            "labels": labels,
            "splits": splits,
        }
