"""GQ-CNN grasp quality: the Dex-Net-format HDF5 dataset, models, training, evaluation and inference.

Names load lazily, so ``from rtg.grasp_net import GraspDatasetWriter`` does not import torch.
"""

from __future__ import annotations

import importlib
from typing import Any

__all__ = [
    "GraspDatasetWriter",
    "GraspDatasetReader",
    "GraspDataset",
    "ChunkShuffleSampler",
    "compute_splits",
    "import_dexnet",
    "DexNetFields",
    "export_dexnet",
    "dataset_report",
    "build_model",
    "ARCHITECTURES",
    "TrainConfig",
    "train_model",
    "evaluate_checkpoint",
    "QualityModel",
]

_WHERE = {
    "GraspDatasetWriter": "rtg.grasp_net.dataset",
    "GraspDatasetReader": "rtg.grasp_net.dataset",
    "GraspDataset": "rtg.grasp_net.torch_dataset",
    "ChunkShuffleSampler": "rtg.grasp_net.torch_dataset",
    "compute_splits": "rtg.grasp_net.splits",
    "import_dexnet": "rtg.grasp_net.dexnet_io",
    "DexNetFields": "rtg.grasp_net.dexnet_io",
    "export_dexnet": "rtg.grasp_net.dexnet_io",
    "dataset_report": "rtg.grasp_net.check",
    "build_model": "rtg.grasp_net.models",
    "ARCHITECTURES": "rtg.grasp_net.models",
    "TrainConfig": "rtg.grasp_net.train",
    "train_model": "rtg.grasp_net.train",
    "evaluate_checkpoint": "rtg.grasp_net.evaluate",
    "QualityModel": "rtg.grasp_net.quality",
}


def __getattr__(name: str) -> Any:
    if name in _WHERE:
        return getattr(importlib.import_module(_WHERE[name]), name)
    raise AttributeError(f"module 'rtg.grasp_net' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(__all__)
