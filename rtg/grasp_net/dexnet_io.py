"""Import and export Dex-Net 2.0 tensor folders.

A Dex-Net 2.0 folder is ``config.json``, ``tensors/<field>_%05d.npz`` (the array under key ``arr_0``,
1000 datapoints per file) and ``splits/<name>/{train,val}_indices.npz``. The legacy flat layout keeps the
tensor files directly in the folder. Export stores rtg's file attributes in ``config.json`` under
``"rtg_attrs"``, so HDF5 → folder → HDF5 is exact.
"""

from __future__ import annotations

import json
import os
import re
from pathlib import Path

import numpy as np
from tqdm.auto import tqdm

from rtg.errors import ConfigError, DatasetFormatError
from rtg.grasp_net.dataset import GraspDatasetReader, GraspDatasetWriter
from rtg.grasp_net.format import DEFAULT_METRIC_THRESH, FORMAT_VERSION, OPTIONAL_FIELDS, REQUIRED_FIELDS, field_spec
from rtg.jsonio import write_json

__all__ = ["import_dexnet", "export_dexnet", "DATAPOINTS_PER_FILE"]

DATAPOINTS_PER_FILE = 1000
_TENSOR_RE = re.compile(r"^(?P<field>.+)_(?P<idx>\d{5})\.npz$")


def _load_npz(path: Path) -> np.ndarray:
    try:
        with np.load(path, allow_pickle=False) as z:
            if "arr_0" not in z:
                raise DatasetFormatError(f"{path}: expected an array under key 'arr_0', found keys {list(z.keys())}")
            return z["arr_0"]
    except (OSError, ValueError) as exc:
        raise DatasetFormatError(f"{path}: expected a readable .npz file: {exc}") from exc


def _scan(tensor_dir: Path) -> dict[str, dict[int, Path]]:
    files: dict[str, dict[int, Path]] = {}
    for p in tensor_dir.iterdir():
        m = _TENSOR_RE.match(p.name)
        if m:
            files.setdefault(m["field"], {})[int(m["idx"])] = p
    return files


def _fit_dtype(a: np.ndarray, name: str, path: Path) -> np.ndarray:
    spec = field_spec(name)
    if spec.shape == () and a.ndim == 2 and a.shape[1] == 1:  # (N, 1) column vectors in some exports
        a = a[:, 0]
    if a.ndim != len(spec.shape) + 1 or a.shape[1:] != spec.shape:
        raise DatasetFormatError(f"{path}: field {name!r}: expected shape {spec.describe()}, found {a.shape}")
    cast = a.astype(spec.dtype)
    if np.issubdtype(spec.dtype, np.integer) and not np.array_equal(cast, a):
        raise DatasetFormatError(
            f"{path}: field {name!r}: values do not fit {spec.dtype.name} without loss (found dtype {a.dtype})"
        )
    return cast


def import_dexnet(
    folder: str | os.PathLike[str],
    out: str | os.PathLike[str],
    *,
    overwrite: bool = False,
    compression: str | None = "gzip",
    val_fraction: float = 0.2,
    split_seed: int = 0,
    progress: bool = True,
) -> int:
    """Convert a Dex-Net 2.0 tensor folder (or the legacy flat folder) into rtg's HDF5 file.

    Stored splits are copied; when the folder has none, rtg's three splits are computed (seeded). Fields
    rtg does not use (``binary_ims_raw`` …) are ignored. File attributes come from ``config.json``'s
    ``"rtg_attrs"`` when present (an rtg export), else Dex-Net defaults (``metric_thresh`` 0.002, intrinsics
    unknown = NaN, gripper width 0.05 m as in Dex-Net 2.0's ABB YuMi gripper).

    Args:
        folder: the tensor folder.
        out: the ``.h5`` to write.
        overwrite: replace ``out`` if it exists.
        compression: HDF5 compression of the datasets, one of
            :data:`rtg.grasp_net.dataset.COMPRESSIONS` (``None``: uncompressed).
        val_fraction, split_seed: for the computed splits when the folder has none.
        progress: show a tqdm bar.

    Returns:
        Number of datapoints written.

    Raises:
        DatasetFormatError: no tensors, a missing field, a gap in file indices, mismatched counts between fields
            (the message names the field and file), or a file with a wrong shape.
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise DatasetFormatError(f"{folder}: expected a Dex-Net tensor folder, found no such directory")
    tensor_dir = folder / "tensors" if (folder / "tensors").is_dir() else folder
    files = _scan(tensor_dir)
    if not files:
        raise DatasetFormatError(f"{tensor_dir}: expected tensors named <field>_%05d.npz, found none")
    for name in REQUIRED_FIELDS:
        if name not in files:
            raise DatasetFormatError(
                f"{tensor_dir}: field {name!r}: expected files {name}_%05d.npz, found none "
                f"(fields present: {', '.join(sorted(files))})"
            )
    fields = list(REQUIRED_FIELDS) + [n for n in OPTIONAL_FIELDS if n in files]
    indices = sorted(files["depth_ims_tf_table"])
    if indices != list(range(indices[0], indices[0] + len(indices))):
        raise DatasetFormatError(f"{tensor_dir}: field 'depth_ims_tf_table': file indices have gaps: {indices}")
    for name in fields:
        if sorted(files[name]) != indices:
            missing = sorted(set(indices) - set(files[name]))
            extra = sorted(set(files[name]) - set(indices))
            raise DatasetFormatError(
                f"{tensor_dir}: field {name!r}: expected files with the indices of depth_ims_tf_table, "
                f"missing {missing[:5]}, extra {extra[:5]}"
            )
    config: dict = {}
    if (folder / "config.json").is_file():
        try:
            config = json.loads((folder / "config.json").read_text())
        except json.JSONDecodeError as exc:
            raise DatasetFormatError(f"{folder / 'config.json'}: expected JSON: {exc}") from exc
    attrs = config.get("rtg_attrs", {})
    K = np.asarray(attrs.get("camera_intrinsics", np.full((3, 3), np.nan)), dtype=np.float64)
    writer = GraspDatasetWriter(
        out,
        camera_intrinsics=K,
        gripper_width=float(attrs.get("gripper_width", 0.05)),
        generator_config=attrs.get("generator_config", {"source": "dexnet", "folder": str(folder)}),
        seed=int(attrs.get("seed", 0)),
        metric_thresh=float(attrs.get("metric_thresh", DEFAULT_METRIC_THRESH)),
        include_grasp_success="grasp_success" in fields,
        compression=compression,
        overwrite=overwrite,
    )
    try:
        for k in tqdm(indices, desc="import-dexnet", unit="file", disable=not progress):
            shard = {}
            for name in fields:
                shard[name] = _fit_dtype(_load_npz(files[name][k]), name, files[name][k])
            counts = {n: len(a) for n, a in shard.items()}
            if len(set(counts.values())) != 1:
                ref = counts["depth_ims_tf_table"]
                bad = next(n for n, c in counts.items() if c != ref)
                raise DatasetFormatError(
                    f"{files[bad][k]}: field {bad!r}: expected {ref} datapoints like "
                    f"{files['depth_ims_tf_table'][k].name}, found {counts[bad]}"
                )
            writer.append_shard(shard, shard_id=k)
        splits_dir = folder / "splits"
        stored = {}
        if splits_dir.is_dir():
            for d in sorted(p for p in splits_dir.iterdir() if p.is_dir()):
                parts = []
                for part in ("train_indices", "val_indices"):
                    p = d / f"{part}.npz"
                    if not p.is_file():
                        raise DatasetFormatError(f"{d}: split {d.name!r}: expected {part}.npz, found none")
                    parts.append(_load_npz(p).astype(np.int64).reshape(-1))
                stored[d.name] = (parts[0], parts[1])
        if stored:
            writer.store_splits(stored)
        else:
            writer.write_splits(val_fraction=val_fraction, seed=split_seed)
        return writer.num_rows
    except BaseException:
        writer.close()
        Path(out).unlink(missing_ok=True)
        raise
    finally:
        writer.close()


def export_dexnet(
    h5_path: str | os.PathLike[str],
    out_dir: str | os.PathLike[str],
    *,
    datapoints_per_file: int = DATAPOINTS_PER_FILE,
    overwrite: bool = False,
    progress: bool = True,
) -> int:
    """Write an rtg HDF5 file as a Dex-Net 2.0 tensor folder.

    Args:
        h5_path: the ``.h5`` file (validated, NaN scan included).
        out_dir: the folder to create (``config.json``, ``tensors/``, ``splits/``).
        datapoints_per_file: rows per ``.npz`` (Dex-Net: 1000).
        overwrite: allow writing into an existing non-empty folder.
        progress: show a tqdm bar.

    Returns:
        Number of datapoints written.
    """
    if datapoints_per_file < 1:
        raise ConfigError(f"datapoints_per_file: expected >= 1, found {datapoints_per_file}")
    out_dir = Path(out_dir)
    if out_dir.exists() and any(out_dir.iterdir()) and not overwrite:
        raise ConfigError(f"{out_dir}: folder exists and is not empty; write into it with overwrite=True (--overwrite)")
    with GraspDatasetReader(h5_path) as r:
        (out_dir / "tensors").mkdir(parents=True, exist_ok=True)
        n = r.num_rows
        n_files = (n + datapoints_per_file - 1) // datapoints_per_file
        for k in tqdm(range(n_files), desc="export-dexnet", unit="file", disable=not progress):
            s = slice(k * datapoints_per_file, min((k + 1) * datapoints_per_file, n))
            for name in r.fields:
                np.savez_compressed(out_dir / "tensors" / f"{name}_{k:05d}.npz", r.read(name, s))
        for name in r.split_names:
            train, val = r.split(name)
            d = out_dir / "splits" / name
            d.mkdir(parents=True, exist_ok=True)
            np.savez_compressed(d / "train_indices.npz", train)
            np.savez_compressed(d / "val_indices.npz", val)
        config = {
            "datapoints_per_file": datapoints_per_file,
            "num_datapoints": n,
            "fields": {
                name: {"dtype": field_spec(name).dtype.name, "height": 32, "width": 32, "channels": 1}
                if name == "depth_ims_tf_table"
                else {"dtype": field_spec(name).dtype.name, "shape": list(field_spec(name).shape)}
                for name in r.fields
            },
            "rtg_attrs": {
                "format_version": FORMAT_VERSION,
                "metric_thresh": r.metric_thresh,
                "camera_intrinsics": [[None if np.isnan(x) else float(x) for x in row] for row in r.camera_intrinsics],
                "gripper_width": r.gripper_width,
                "generator_config": r.generator_config,
                "seed": r.seed,
            },
        }
    write_json(config, out_dir / "config.json")
    return n
