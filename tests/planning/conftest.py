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


@pytest.fixture(scope="session")
def model_path() -> Path:
    """The shipped checkpoint ``data/models/gqcnn-cpu.pt`` (so ``QualityModel.load`` and the default path run)."""
    from rtg.grasp_net.quality import SHIPPED_CHECKPOINT
    from rtg.paths import data_path

    return data_path(*SHIPPED_CHECKPOINT)


@pytest.fixture(scope="session")
def model(model_path):
    from rtg.grasp_net.quality import QualityModel

    return QualityModel.load(model_path)
