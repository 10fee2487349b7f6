"""Every ``rtg`` command that writes JSON, on a tiny input, read back with a strict parser (no NaN / Infinity).

Strict parsers (jq, JavaScript, ``json.loads(..., parse_constant=...)``) refuse ``NaN`` and ``Infinity``; rtg
writes them as null. ``rtg bench detect --scenes 1`` leaves most query kinds empty, so its per-kind rates are
NaN before they are written.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from rtg.cli import main
from rtg.jsonio import write_json


def _refuse(name: str) -> None:
    raise ValueError(f"not strict JSON: {name}")


def _strict(path: Path) -> object:
    return json.loads(path.read_text(), parse_constant=_refuse)


@pytest.fixture(scope="module")
def tiny_dataset(tmp_path_factory) -> Path:
    """``rtg dataset generate`` with one object, two poses, four grasps each (its ``--json`` is checked too)."""
    folder = tmp_path_factory.mktemp("data")
    out = folder / "tiny.h5"
    assert main(["dataset", "generate", "--out", str(out), "--split", "primitives", "--objects", "1", "--poses", "2",
                 "--grasps-per-image", "4", "--no-progress", "--json", str(folder / "generate.json")]) == 0
    _strict(folder / "generate.json")
    return out


@pytest.fixture(scope="module")
def scene_files(tmp_path_factory) -> tuple[Path, Path]:
    """A rendered World scene as ``depth.npy`` (metres) and ``K.json``."""
    from rtg.sim import SimConfig, World

    folder = tmp_path_factory.mktemp("scene")
    with World(SimConfig(num_objects=1, object_split="test")) as world:
        obs = world.reset(seed=3)
    np.save(folder / "depth.npy", obs.depth.astype(np.float32))
    write_json(np.asarray(obs.K), folder / "K.json")
    return folder / "depth.npy", folder / "K.json"


COMMANDS = {
    "bench sim": ["bench", "sim", "--scenes", "1", "--frames", "1", "--steps", "10", "--objects", "0"],
    "bench detect": ["bench", "detect", "--scenes", "1", "--split", "primitives", "--max-objects", "1",
                     "--no-depth-only", "--no-progress"],
    "bench trajectory": ["bench", "trajectory", "--n-reaches", "1", "--repeats", "1", "--horizon", "20",
                         "--no-crocoddyl"],
    "bench net": ["bench", "net", "--arch", "gqcnn-cpu", "--threads", "1", "--infer-batch", "8", "--repeats", "1"],
    "bench dataset": ["bench", "dataset", "--split", "primitives", "--objects", "1", "--poses", "1",
                      "--grasps-per-image", "4", "--repeats", "1"],
    "bench plan": ["bench", "plan", "--scenes", "1", "--searches", "random", "--budget", "2"],
    "bench pipeline-search": ["bench", "pipeline-search", "--scenes", "1", "--objects", "1", "--methods", "random",
                              "--repeats", "1", "--budget", "2", "--dense", "50", "--refine-top", "1",
                              "--refine-rounds", "1", "--refine-samples", "5", "--no-progress"],
    "bench soak": ["bench", "soak", "--n", "1", "--checkpoints", "1", "--budget", "2", "--objects", "1"],
    "bench bo": ["bench", "bo", "--objects", "cuboid", "--methods", "random", "--repeats", "1", "--budget", "4",
                 "--grid-2d", "5", "--no-overhead", "--quiet"],
    "bench bo-physics": ["bench", "bo-physics", "--objects", "cuboid", "--grid", "3", "--normal-models", "patch"],
    "episodes": ["episodes", "--n", "1", "--budget", "2", "--max-objects", "1", "--quiet"],
    "bench bo-functions": ["bench", "bo-functions", "--functions", "branin", "--methods", "random", "--seeds", "1",
                           "--budget-factors", "1", "--no-overhead", "--quiet"],
    "bench bo --hand barrett": ["bench", "bo", "--hand", "barrett", "--objects", "cuboid", "--methods", "random",
                                "--repeats", "1", "--budget", "4", "--grid-2d", "3", "--off-grid-points", "1",
                                "--no-overhead", "--quiet"],
    "bench bo-barrett-physics": ["bench", "bo-barrett-physics", "--objects", "cuboid", "--grid", "3", "--every", "2"],
    "bench stream": ["bench", "stream", "--synthetic-gib", "0.003", "--delete-synthetic", "--read-batches", "2",
                     "--train-steps", "2", "--eval-rows", "128", "--repeats", "1", "--caches", "cold"],
}


@pytest.mark.parametrize("name", list(COMMANDS))
def test_command_json_is_strict(name: str, tmp_path: Path, capsys) -> None:
    argv = list(COMMANDS[name])
    if name == "episodes":
        argv += ["--out", str(tmp_path / "episodes")]
    if name == "bench pipeline-search":
        argv += ["--out", str(tmp_path / "pipeline_search")]
    if name == "bench stream":
        argv += ["--synthetic-out", str(tmp_path / "synthetic.h5")]
    if name == "bench bo --hand barrett":
        argv += ["--barrett-grid-dir", str(tmp_path / "grids")]
    if name == "bench bo-barrett-physics":
        argv += ["--grid-dir", str(tmp_path / "grids")]
    assert main([*argv, "--json", str(tmp_path / "out.json")]) == 0
    doc = _strict(tmp_path / "out.json")
    assert isinstance(doc, dict) and doc
    if name == "bench detect":
        by_kind = doc["results"]["grabcut"]["preferred_by_kind"]
        assert any(v["rate"] is None and v["n"] == 0 for v in by_kind.values()), "an empty kind: null rate"
    if name == "episodes":
        for line in (tmp_path / "episodes" / "episodes.jsonl").read_text().splitlines():
            json.loads(line, parse_constant=_refuse)
        _strict(tmp_path / "episodes" / "report.json")


def test_plan_json_is_strict(scene_files: tuple[Path, Path], tmp_path: Path) -> None:
    depth, K = scene_files
    assert main(["plan", "--depth", str(depth), "--intrinsics", str(K), "--search", "random", "--budget", "2",
                 "--json", str(tmp_path / "plan.json")]) == 0
    _strict(tmp_path / "plan.json")


def test_dataset_check_and_evaluate_net_json_are_strict(tiny_dataset: Path, tmp_path: Path) -> None:
    from rtg.grasp_net.quality import SHIPPED_CHECKPOINT
    from rtg.paths import data_path

    assert main(["dataset", "check", str(tiny_dataset), "--json", str(tmp_path / "check.json")]) == 0
    _strict(tmp_path / "check.json")
    assert main(["evaluate-net", "--model", str(data_path(*SHIPPED_CHECKPOINT)), "--data", str(tiny_dataset),
                 "--split", "all", "--json", str(tmp_path / "eval.json")]) == 0
    _strict(tmp_path / "eval.json")


def test_train_and_sweep_reports_are_strict(tiny_dataset: Path, tmp_path: Path) -> None:
    """``rtg train`` writes report.json and ``rtg train --sweep`` sweep.json (neither has ``--json``)."""
    common = ["--data", str(tiny_dataset), "--epochs", "1", "--batch-size", "2", "--arch", "gqcnn-cpu-tiny",
              "--split", "image_wise"]
    assert main(["train", *common, "--out", str(tmp_path / "run")]) == 0
    report = _strict(tmp_path / "run" / "report.json")
    assert isinstance(report, dict) and report["history"]
    assert main(["train", *common, "--out", str(tmp_path / "sweep"), "--sweep", "lr=0.005,0.01"]) == 0
    sweep = _strict(tmp_path / "sweep" / "sweep.json")
    assert isinstance(sweep, dict) and sweep
