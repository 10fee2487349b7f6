"""Inference (QualityModel), evaluation and the train / evaluate-net CLI on a tiny trained run."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
import torch
from sklearn.metrics import accuracy_score, roc_auc_score

from rtg.cli import main
from rtg.errors import AssetError, CheckpointError, RtgError
from rtg.grasp.crop import extract_crops
from rtg.grasp_net.checkpoint import load_checkpoint, save_atomic
from rtg.grasp_net.dataset import GraspDatasetReader
from rtg.grasp_net.quality import QualityModel
from rtg.testing.datasets import make_dataset


@pytest.fixture(scope="module")
def trained(tmp_path_factory) -> tuple[Path, Path]:
    d = tmp_path_factory.mktemp("q")
    data = make_dataset(d / "d.h5", n_shards=2, rows=150, seed=2)
    rc = main(["train", "--data", str(data), "--out", str(d / "run"), "--epochs", "2", "--seed", "1",
               "--device", "auto", "--split", "image_wise"])
    assert rc == 0
    return data, d / "run"


def test_load_paths_and_determinism(trained, tmp_path, monkeypatch) -> None:
    data, run = trained
    a = QualityModel.load(run)
    b = QualityModel.load(run / "model_final.pt")
    assert a.arch == "gqcnn-cpu" and a.checkpoint == run / "model_final.pt"
    with GraspDatasetReader(data) as r:
        ims, z = r.read("depth_ims_tf_table"), r.read("hand_poses")[:, 2]
    p1, p2 = a.predict_crops(ims, z), b.predict_crops(ims, z)
    assert p1.shape == (300,) and np.all((p1 >= 0) & (p1 <= 1))
    np.testing.assert_array_equal(p1, p2)
    np.testing.assert_array_equal(p1, a.predict_crops(ims, z))
    # batching does not change a score beyond float rounding
    small = QualityModel.load(run, batch_size=7)
    np.testing.assert_allclose(small.predict_crops(ims, z), p1, atol=1e-6)
    # independent forward pass with the stored normalisation
    ck = load_checkpoint(run / "model_final.pt")
    n = ck["norm"]
    with torch.no_grad():
        logits = a.model((torch.from_numpy(ims).permute(0, 3, 1, 2) - n["image_mean"]) / n["image_std"],
                         (torch.from_numpy(z)[:, None] - n["z_mean"]) / n["z_std"])
    np.testing.assert_allclose(p1, torch.softmax(logits.double(), 1)[:, 1].numpy(), atol=1e-6)
    # the shipped location through RTG_DATA
    (tmp_path / "models").mkdir()
    shutil.copy(run / "model_final.pt", tmp_path / "models" / "gqcnn-cpu.pt")
    monkeypatch.setenv("RTG_DATA", str(tmp_path))
    np.testing.assert_allclose(QualityModel.load().predict_crops(ims[:10], z[:10]), p1[:10], atol=1e-6)
    monkeypatch.setenv("RTG_DATA", str(tmp_path / "nowhere"))
    with pytest.raises(AssetError, match="gqcnn-cpu.pt"):
        QualityModel.load()


def test_predict_on_a_depth_image(trained) -> None:
    _, run = trained
    qm = QualityModel.load(run)
    rng = np.random.default_rng(0)
    depth = (0.7 + 0.01 * rng.standard_normal((120, 160))).astype(np.float32)
    depth[40:80, 60:70] = 0.66
    grasps = np.column_stack([rng.uniform(10, 150, 20), rng.uniform(10, 110, 20), rng.uniform(0.64, 0.7, 20),
                              rng.uniform(-np.pi / 2, np.pi / 2, 20)])
    p = qm.predict(depth, grasps)
    assert p.shape == (20,) and np.all(np.isfinite(p))
    np.testing.assert_array_equal(p, qm.predict_crops(extract_crops(depth, grasps), grasps[:, 2]))
    np.testing.assert_array_equal(p, qm.predict(depth, grasps))
    assert qm.predict(depth, np.zeros((0, 4))).shape == (0,)
    with pytest.raises(RtgError, match="outside"):
        qm.predict(depth, np.array([[200.0, 50.0, 0.7, 0.0]]))
    with pytest.raises(RtgError, match=r"depth: expected shape \(H, W\)"):
        qm.predict(depth[None], grasps)
    with pytest.raises(RtgError, match=r"grasps: expected shape \(N, 4\)"):
        qm.predict(depth, grasps[:, :3])
    with pytest.raises(RtgError, match="z > 0"):
        qm.predict(depth, np.array([[50.0, 50.0, -0.7, 0.0]]))
    with pytest.raises(RtgError, match=r"images: expected shape \(N, 32, 32, 1\)"):
        qm.predict_crops(np.zeros((3, 28, 28, 1)), np.ones(3))
    with pytest.raises(RtgError, match="z: expected 3"):
        qm.predict_crops(np.zeros((3, 32, 32, 1)), np.ones(2))


def test_bad_checkpoints(trained, tmp_path) -> None:
    _, run = trained
    good = run / "model_final.pt"
    cut = tmp_path / "cut.pt"
    cut.write_bytes(good.read_bytes()[:5000])
    with pytest.raises(CheckpointError, match="corrupted"):
        QualityModel.load(cut)
    ck = load_checkpoint(good)
    other = dict(ck, arch="gqcnn-2.0")  # weights of gqcnn-cpu labelled as gqcnn-2.0
    save_atomic(other, tmp_path / "other.pt")
    with pytest.raises(CheckpointError, match="does not match|do not fit"):
        QualityModel.load(tmp_path / "other.pt")
    from rtg.grasp_net.models import ARCHITECTURES, config_to_dict

    swapped = dict(ck, arch="gqcnn-2.0", arch_config=config_to_dict(ARCHITECTURES["gqcnn-2.0"]))
    save_atomic(swapped, tmp_path / "swapped.pt")
    with pytest.raises(CheckpointError, match="do not fit"):
        QualityModel.load(tmp_path / "swapped.pt")
    torch.save({"weights": torch.zeros(3)}, tmp_path / "foreign.pt")
    with pytest.raises(CheckpointError, match="rtg GQ-CNN checkpoint"):
        QualityModel.load(tmp_path / "foreign.pt")
    with pytest.raises(CheckpointError, match="not found"):
        QualityModel.load(tmp_path / "absent.pt")
    (tmp_path / "unfinished").mkdir()
    with pytest.raises(CheckpointError, match="model_final.pt"):
        QualityModel.load(tmp_path / "unfinished")


def test_evaluate_net_cli_matches_sklearn(trained, tmp_path) -> None:
    data, run = trained
    out = tmp_path / "e.json"
    assert main(["evaluate-net", "--model", str(run), "--data", str(data), "--split", "val", "--json", str(out)]) == 0
    rep = json.loads(out.read_text())
    assert rep["split"] == "image_wise" and rep["subset"] == "val"
    assert Path(rep["roc_png"]).read_bytes()[:4] == b"\x89PNG"
    qm = QualityModel.load(run)
    with GraspDatasetReader(data) as r:
        _, val = r.split("image_wise")
        val = np.sort(val)
        ims, z = r.read("depth_ims_tf_table", val), r.read("hand_poses", val)[:, 2]
        y = r.labels("robust_ferrari_canny", val)
    p = qm.predict_crops(ims, z)
    assert rep["n"] == len(val)
    assert rep["accuracy"] == pytest.approx(accuracy_score(y, p > 0.5))
    assert rep["auc"] == pytest.approx(roc_auc_score(y, p), abs=1e-9)
    assert rep["baseline_accuracy"] == pytest.approx(1 - y.mean())
    (tn, fp), (fn, tp) = rep["confusion"]
    assert tn + fp + fn + tp == len(val) and tp + fn == int(y.sum())
    hist = json.loads((run / "report.json").read_text())["history"]
    assert len(hist) == 2
    assert hist[-1]["val_accuracy"] == pytest.approx(rep["accuracy"])
