"""Fixtures for the planning tests: one seeded World scene (saved as arrays), an empty-table scene, and a
real GQ-CNN checkpoint (the shipped one when present, else a tiny one trained here on synthetic crops)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

SCENE_SEED = 3


@dataclass(frozen=True)
class Scene:
    """A rendered frame and its ground truth."""

    depth: np.ndarray  # (H, W) float32 m
    rgb: np.ndarray  # (H, W, 3) uint8
    seg: np.ndarray  # (H, W) int32 object id, -1 background
    K: np.ndarray  # (3, 3)
    T_world_cam: np.ndarray  # (4, 4)
    colors: tuple[str, ...]  # colour name per object id
    names: tuple[str, ...]  # asset name per object id


def _scene(num_objects: int, seed: int) -> Scene:
    from rtg.sim import SimConfig, World

    world = World(SimConfig(num_objects=num_objects, object_split="test"))
    try:
        obs = world.reset(seed=seed)
    finally:
        world.close()
    return Scene(obs.depth.copy(), obs.rgb.copy(), obs.seg.copy(), np.array(obs.K), np.array(obs.T_world_cam),
                 tuple(o.color for o in obs.objects), tuple(o.name for o in obs.objects))


@pytest.fixture(scope="session")
def scene() -> Scene:
    """``World(SimConfig(num_objects=2, object_split="test")).reset(3)``: two visible objects."""
    s = _scene(2, SCENE_SEED)
    assert all((s.seg == i).sum() > 500 for i in range(2)), "both objects must be visible"
    assert s.colors[0] != s.colors[1]
    return s


@pytest.fixture(scope="session")
def empty_scene() -> Scene:
    """The same camera and table without objects."""
    return _scene(0, SCENE_SEED)


def _synthetic_dataset(path: Path, rng: np.random.Generator, n: int = 384) -> Path:
    """Crops with a learnable label (a narrow ridge along the middle row is positive)."""
    from rtg.grasp_net.dataset import GraspDatasetWriter

    K = np.array([[525.0, 0.0, 320.0], [0.0, 525.0, 240.0], [0.0, 0.0, 1.0]])
    pos = rng.random(n) < 0.4
    rfc = np.where(pos, rng.uniform(0.003, 0.01, n), rng.uniform(0.0, 0.0019, n)).astype(np.float32)
    rows = np.arange(32)[None, :, None]
    sigma = np.where(pos, 2.0, 7.0)[:, None, None]
    im = 0.72 - 0.03 * np.exp(-((rows - 15.5) ** 2) / (2 * sigma**2)) * np.ones((n, 32, 32))
    im = (im + rng.normal(0, 0.0005, im.shape)).astype(np.float32)
    hand = np.zeros((n, 7), np.float32)
    hand[:, 0], hand[:, 1] = rng.uniform(100, 380, n), rng.uniform(100, 540, n)
    hand[:, 2] = rng.uniform(0.68, 0.74, n)
    hand[:, 3] = rng.uniform(-np.pi / 2, np.pi / 2, n)
    hand[:, 4], hand[:, 5], hand[:, 6] = hand[:, 0] - 240, hand[:, 1] - 320, 60.0
    shard = {
        "depth_ims_tf_table": im[..., None],
        "hand_poses": hand,
        "robust_ferrari_canny": rfc,
        "ferrari_canny": rfc,
        "force_closure": (rfc > 0.001).astype(np.uint8),
        "object_labels": rng.integers(0, 8, n).astype(np.int32),
        "pose_labels": rng.integers(0, 3, n).astype(np.int32),
        "image_labels": rng.integers(0, 32, n).astype(np.int32),
    }
    with GraspDatasetWriter(path, camera_intrinsics=K, gripper_width=0.08, generator_config={"test": "planning"},
                            seed=0) as w:
        w.append_shard(shard, shard_id=0)
        w.write_splits()
    return path


@pytest.fixture(scope="session")
def model_path(tmp_path_factory) -> Path:
    """A real checkpoint file: the shipped ``data/models/gqcnn-cpu.pt`` when present, else a tiny GQ-CNN
    trained for one epoch here (so ``QualityModel.load`` and the whole default code path run)."""
    from rtg.grasp_net.quality import SHIPPED_CHECKPOINT
    from rtg.paths import data_path

    shipped = data_path(*SHIPPED_CHECKPOINT, must_exist=False)
    if shipped.is_file():
        return shipped
    import torch

    from rtg.grasp_net.train import TrainConfig, train_model

    d = tmp_path_factory.mktemp("planning_model")
    data = _synthetic_dataset(d / "synthetic.h5", np.random.default_rng(0))
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        res = train_model(data, d / "run", TrainConfig(epochs=1, seed=0, device="cpu", split="image_wise"),
                          progress=False)
    finally:
        torch.set_num_threads(threads)
    return res.final_checkpoint


@pytest.fixture(scope="session")
def model(model_path):
    from rtg.grasp_net.quality import QualityModel

    return QualityModel.load(model_path)
