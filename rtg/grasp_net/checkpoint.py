"""GQ-CNN checkpoint files: atomic save, validated load."""

from __future__ import annotations

import os
import pickle
import zipfile
from pathlib import Path
from typing import Any

import torch

from rtg.errors import CheckpointError
from rtg.jsonio import atomic_path

__all__ = ["CHECKPOINT_FORMAT", "save_atomic", "load_checkpoint", "FINAL_NAME", "LAST_NAME"]

CHECKPOINT_FORMAT = "rtg-gqcnn/1"
FINAL_NAME = "model_final.pt"
"""The weights-only checkpoint a finished training run writes (what ``QualityModel.load(run_dir)`` reads)."""
LAST_NAME = "checkpoint_last.pt"
"""The full resumable state written after every epoch."""

_REQUIRED = ("format", "arch", "arch_config", "state_dict", "norm", "metric_thresh", "label_field")


def save_atomic(obj: dict[str, Any], path: str | os.PathLike[str]) -> None:
    """``torch.save`` to a temporary file in the same folder, then ``os.replace`` (never a half-written file)."""
    with atomic_path(path) as tmp:
        torch.save(obj, tmp)


def load_checkpoint(path: str | os.PathLike[str], *, map_location: str | torch.device = "cpu") -> dict[str, Any]:
    """Load and check a checkpoint written by :mod:`rtg.grasp_net.train`.

    Raises:
        CheckpointError: missing, unreadable/corrupted, or not an rtg GQ-CNN checkpoint (names the file and
            what was expected/found).
    """
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"{path}: checkpoint file not found")
    try:
        ck = torch.load(path, map_location=map_location, weights_only=True)
    except (RuntimeError, EOFError, OSError, pickle.UnpicklingError, zipfile.BadZipFile, ValueError) as exc:
        msg = f"{path}: expected a torch checkpoint, found an unreadable/corrupted file: {exc}"
        raise CheckpointError(msg) from exc
    if not isinstance(ck, dict) or ck.get("format") != CHECKPOINT_FORMAT:
        found = ck.get("format") if isinstance(ck, dict) else type(ck).__name__
        raise CheckpointError(f"{path}: expected an rtg GQ-CNN checkpoint ({CHECKPOINT_FORMAT}), found {found!r}")
    missing = [k for k in _REQUIRED if k not in ck]
    if missing:
        raise CheckpointError(f"{path}: checkpoint entry {missing[0]!r}: expected present, found missing")
    return ck
