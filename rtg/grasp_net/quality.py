"""``QualityModel``: the GQ-CNN inference API, Q(I, g) = probability that image grasp g succeeds."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np
import torch

from rtg.errors import CheckpointError, InputError
from rtg.grasp_net.checkpoint import FINAL_NAME, load_checkpoint
from rtg.grasp_net.models import ARCHITECTURES, GQCNN, build_model, config_from_dict
from rtg.grasp_net.train import Normalization

__all__ = ["QualityModel", "SHIPPED_CHECKPOINT"]

SHIPPED_CHECKPOINT = ("models", "gqcnn-cpu.pt")
"""Location of the shipped checkpoint inside the data folder (:func:`rtg.paths.data_path`)."""


class QualityModel:
    """A trained GQ-CNN with its normalisation, ready to score grasps (CPU, eval mode, deterministic).

    Use :meth:`load`. ``predict`` and ``predict_crops`` are pure functions of their inputs.

    Attributes:
        arch: architecture name.
        metric_thresh: the label threshold the model was trained with.
        checkpoint: the file it was loaded from.
        info: the checkpoint's metadata (train config, history, dataset).
    """

    def __init__(self, model: GQCNN, norm: Normalization, *, arch: str, metric_thresh: float,
                 checkpoint: Path | None = None, info: dict[str, Any] | None = None, batch_size: int = 1024) -> None:
        self.model = model.eval()
        self.norm = norm
        self.arch = arch
        self.metric_thresh = metric_thresh
        self.checkpoint = checkpoint
        self.info = info or {}
        self.batch_size = int(batch_size)
        self.image_size = model.config.image_size

    @classmethod
    def load(cls, path: str | os.PathLike[str] | None = None, *, batch_size: int = 1024) -> QualityModel:
        """Load a checkpoint.

        Args:
            path: None → the shipped checkpoint (``data/models/gqcnn-cpu.pt``); a file → that checkpoint;
                a folder → a training run's ``model_final.pt``.
            batch_size: grasps per forward pass.

        Raises:
            AssetError: the shipped checkpoint is missing.
            CheckpointError: the file is missing, corrupted, from an unknown architecture, or its weights do
                not fit the architecture it names; a run folder without ``model_final.pt``.
        """
        if path is None:
            from rtg.paths import data_path

            path = data_path(*SHIPPED_CHECKPOINT)
        path = Path(path)
        if path.is_dir():
            if not (path / FINAL_NAME).is_file():
                raise CheckpointError(
                    f"{path}: expected a finished training run with {FINAL_NAME}, found none "
                    "(still training? resume it with --resume)"
                )
            path = path / FINAL_NAME
        ck = load_checkpoint(path)
        arch = ck["arch"]
        try:
            cfg = config_from_dict(ck["arch_config"])
        except (KeyError, TypeError, ValueError) as exc:
            raise CheckpointError(f"{path}: entry 'arch_config': expected a GQ-CNN config, found {exc}") from exc
        if arch in ARCHITECTURES and ARCHITECTURES[arch] != cfg:
            raise CheckpointError(f"{path}: architecture {arch!r} in the file does not match rtg's {arch!r} layers")
        model = build_model(cfg)
        try:
            model.load_state_dict(ck["state_dict"], strict=True)
        except RuntimeError as exc:
            raise CheckpointError(
                f"{path}: weights do not fit architecture {arch!r} (written for another architecture?): {exc}"
            ) from exc
        try:
            norm = Normalization(**ck["norm"])
        except TypeError as exc:
            raise CheckpointError(f"{path}: entry 'norm': expected normalisation statistics, found {exc}") from exc
        info = {k: ck[k] for k in ("train_config", "history", "dataset", "label_field") if k in ck}
        return cls(model, norm, arch=arch, metric_thresh=float(ck["metric_thresh"]), checkpoint=path, info=info,
                   batch_size=batch_size)

    def predict_crops(self, images: np.ndarray, z: np.ndarray) -> np.ndarray:
        """Score dataset-style crops.

        Args:
            images: (N, 32, 32, 1) (or (N, 32, 32)) float depth crops, metres (``depth_ims_tf_table``).
            z: (N,) float gripper depths, metres (``hand_poses[:, 2]``).

        Returns:
            (N,) float64 success probabilities in [0, 1].

        Raises:
            InputError: wrong shapes, mismatched N, non-finite values.
        """
        s = self.image_size
        images = np.asarray(images, dtype=np.float32)
        if images.ndim == 3:
            images = images[..., None]
        if images.ndim != 4 or images.shape[1:] != (s, s, 1):
            raise InputError(f"images: expected shape (N, {s}, {s}, 1), found {images.shape}")
        z = np.asarray(z, dtype=np.float32).reshape(-1)
        if len(z) != len(images):
            raise InputError(f"z: expected {len(images)} values (one per image), found {len(z)}")
        if not (np.all(np.isfinite(images)) and np.all(np.isfinite(z))):
            raise InputError("images / z: expected finite values, found NaN or inf")
        out = np.empty(len(images), dtype=np.float64)
        with torch.inference_mode():
            for k in range(0, len(images), self.batch_size):
                im = torch.from_numpy(np.ascontiguousarray(images[k : k + self.batch_size].transpose(0, 3, 1, 2)))
                zz = torch.from_numpy(z[k : k + self.batch_size, None].copy())
                logits = self.model(*self.norm.apply(im, zz))
                out[k : k + len(im)] = torch.softmax(logits, 1)[:, 1].double().numpy()
        return out

    def predict(self, depth: np.ndarray, grasps: np.ndarray) -> np.ndarray:
        """Score image grasps on a full depth image.

        Args:
            depth: (H, W) float32 depth image, metres along the optical axis.
            grasps: (N, 4) ``[u px, v px, z m, theta rad]``.

        Returns:
            (N,) float64 success probabilities in [0, 1].

        Raises:
            InputError: the depth image is not (H, W) or the grasps not (N, 4), or z is not a positive depth.
            GraspError: a grasp centre lies outside the image.
        """
        from rtg.grasp.crop import extract_crops

        depth = np.asarray(depth)
        if depth.ndim != 2:
            raise InputError(f"depth: expected shape (H, W), found {depth.shape}")
        grasps = np.asarray(grasps, dtype=np.float64)
        if grasps.ndim != 2 or grasps.shape[1] != 4:
            raise InputError(f"grasps: expected shape (N, 4) [u, v, z, theta], found {grasps.shape}")
        if len(grasps) == 0:
            return np.zeros(0)
        if not np.all(np.isfinite(grasps[:, 2]) & (grasps[:, 2] > 0)):
            raise InputError("grasps[:, 2]: expected gripper depths z > 0 m, found a non-positive or non-finite z")
        crops = extract_crops(depth, grasps, out_size=self.image_size)
        return self.predict_crops(crops, grasps[:, 2])
