"""Dex-Net 2.0 tensor folder import / export and ``dataset_report``."""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import numpy as np
import pytest

from rtg.errors import DatasetFormatError
from rtg.grasp_net.check import dataset_report
from rtg.grasp_net.dataset import GraspDatasetReader
from rtg.grasp_net.dexnet_io import export_dexnet, import_dexnet
from rtg.testing.datasets import make_dataset


def _assert_same_file(a_path: Path, b_path: Path) -> None:
    with GraspDatasetReader(a_path) as a, GraspDatasetReader(b_path) as b:
        assert a.fields == b.fields and len(a) == len(b)
        for name in a.fields:
            x, y = a.read(name), b.read(name)
            assert x.dtype == y.dtype
            np.testing.assert_array_equal(x, y)
        assert a.split_names == b.split_names
        for s in a.split_names:
            for x, y in zip(a.split(s), b.split(s)):
                np.testing.assert_array_equal(x, y)
        assert a.metric_thresh == b.metric_thresh and a.seed == b.seed
        assert a.gripper_width == b.gripper_width and a.generator_config == b.generator_config
        np.testing.assert_array_equal(a.camera_intrinsics, b.camera_intrinsics)


def test_roundtrip_h5_folder_h5_is_exact(tmp_path: Path) -> None:
    src = make_dataset(tmp_path / "src.h5", n_shards=5, rows=500)  # 2500 rows -> 3 files of 1000
    n = export_dexnet(src, tmp_path / "dexnet", progress=False)
    assert n == 2500
    files = sorted(p.name for p in (tmp_path / "dexnet" / "tensors").glob("hand_poses_*.npz"))
    assert files == ["hand_poses_00000.npz", "hand_poses_00001.npz", "hand_poses_00002.npz"]
    with np.load(tmp_path / "dexnet" / "tensors" / "depth_ims_tf_table_00001.npz") as z:
        assert z["arr_0"].shape == (1000, 32, 32, 1)
    assert (tmp_path / "dexnet" / "splits" / "object_wise" / "val_indices.npz").is_file()
    assert import_dexnet(tmp_path / "dexnet", tmp_path / "back.h5", progress=False) == 2500
    _assert_same_file(src, tmp_path / "back.h5")
    # and folder -> h5 -> folder gives the same arrays
    export_dexnet(tmp_path / "back.h5", tmp_path / "dexnet2", progress=False)
    for p in sorted((tmp_path / "dexnet").rglob("*.npz")):
        q = tmp_path / "dexnet2" / p.relative_to(tmp_path / "dexnet")
        with np.load(p) as x, np.load(q) as y:
            np.testing.assert_array_equal(x["arr_0"], y["arr_0"])


def _write_dexnet_folder(root: Path, counts: list[int], *, flat: bool = False, fields=None) -> Path:
    """A folder like the real Dex-Net 2.0 release (float64 labels, extra fields, no rtg attributes)."""
    rng = np.random.default_rng(0)
    tdir = root if flat else root / "tensors"
    tdir.mkdir(parents=True, exist_ok=True)
    fields = fields or {
        "depth_ims_tf_table": lambda m: rng.random((m, 32, 32, 1)).astype(np.float32),
        "binary_ims_tf": lambda m: rng.random((m, 32, 32, 1)).astype(np.float32),
        "hand_poses": lambda m: rng.random((m, 7)).astype(np.float32),
        "robust_ferrari_canny": lambda m: rng.random(m) * 0.004,
        "ferrari_canny": lambda m: rng.random(m) * 0.004,
        "force_closure": lambda m: (rng.random(m) > 0.5).astype(np.float64),
        "object_labels": lambda m: rng.integers(0, 6, m),
        "pose_labels": lambda m: rng.integers(0, 2, m),
        "image_labels": lambda m: rng.integers(0, 9, m),
    }
    for k, m in enumerate(counts):
        for name, make in fields.items():
            np.savez_compressed(tdir / f"{name}_{k:05d}.npz", make(m))
    if not flat:
        (root / "config.json").write_text(json.dumps({"datapoints_per_file": 1000}))
    return root


@pytest.mark.parametrize("flat", [False, True])
def test_import_real_style_folder(tmp_path: Path, flat: bool) -> None:
    src = _write_dexnet_folder(tmp_path / "d", [1000, 400], flat=flat)
    n = import_dexnet(src, tmp_path / "d.h5", progress=False)
    assert n == 1400
    with GraspDatasetReader(tmp_path / "d.h5") as r:
        assert "grasp_success" not in r.fields
        with np.load(src / ("" if flat else "tensors") / "robust_ferrari_canny_00001.npz") as z:
            expected = z["arr_0"].astype(np.float32)
        np.testing.assert_array_equal(r.read("robust_ferrari_canny", slice(1000, 1400)), expected)
        assert r.read("force_closure").dtype == np.uint8
        assert set(r.split_names) == {"image_wise", "pose_wise", "object_wise"}  # computed, none stored
        assert np.isnan(r.camera_intrinsics).all() and r.metric_thresh == pytest.approx(0.002)


def test_import_errors_say_which(tmp_path: Path) -> None:
    src = _write_dexnet_folder(tmp_path / "d", [100, 50])
    (src / "tensors" / "hand_poses_00000.npz").unlink()  # a required field (optional ones may be absent)
    (src / "tensors" / "hand_poses_00001.npz").unlink()
    with pytest.raises(DatasetFormatError, match="'hand_poses'.*found none"):
        import_dexnet(src, tmp_path / "x.h5", progress=False)
    assert not (tmp_path / "x.h5").exists()

    src = _write_dexnet_folder(tmp_path / "e", [100, 50])
    np.savez_compressed(src / "tensors" / "hand_poses_00001.npz", np.zeros((49, 7), np.float32))
    with pytest.raises(DatasetFormatError, match=r"hand_poses_00001.npz.*'hand_poses'.*expected 50.*found 49"):
        import_dexnet(src, tmp_path / "y.h5", progress=False)
    assert not (tmp_path / "y.h5").exists()

    src = _write_dexnet_folder(tmp_path / "f", [100, 50])
    (src / "tensors" / "ferrari_canny_00001.npz").unlink()
    with pytest.raises(DatasetFormatError, match=r"'ferrari_canny'.*missing \[1\]"):
        import_dexnet(src, tmp_path / "z.h5", progress=False)
    with pytest.raises(DatasetFormatError, match="found none"):
        (tmp_path / "empty").mkdir()
        import_dexnet(tmp_path / "empty", tmp_path / "w.h5", progress=False)


def test_dataset_report_counts(tmp_path: Path) -> None:
    p = make_dataset(tmp_path / "r.h5", n_shards=2, rows=100)
    with h5py.File(p, "r+") as f:
        f["ferrari_canny"][[3, 9]] = np.nan
        f["hand_poses"][5, 2] = np.inf
    rep = dataset_report(p)
    json.dumps(rep)
    assert rep["num_rows"] == 200
    assert rep["fields"]["ferrari_canny"]["nan"] == 2 and rep["fields"]["hand_poses"]["inf"] == 1
    assert rep["fields"]["depth_ims_tf_table"]["shape"] == [200, 32, 32, 1]
    with h5py.File(p) as f:
        rfc = f["robust_ferrari_canny"][()]
        obj = f["object_labels"][()]
        tr = f["splits/object_wise/train_indices"][()]
    assert rep["labels"]["robust_ferrari_canny"]["positive_rate"] == pytest.approx(np.mean(rfc > 0.002))
    assert rep["splits"]["object_wise"]["train"]["positives"] == int(np.sum(rfc[tr] > 0.002))
    assert rep["num_objects"] == len(np.unique(obj))
