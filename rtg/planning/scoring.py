"""The GQ-CNN as the planner's quality function: the loaded model, and crops scaled to the user's camera.

Other cameras than the network's training camera
-------------------------------------------------
The GQ-CNN was trained on crops of ``train_crop_size`` = 96 pixels taken with a camera of focal length
``train_fx`` = 525 px (640×480 Primesense / the simulator's camera) and a 0.08 m jaw. The network must see
the same metric window whatever camera the user has, so that the jaw width in metres, and the object size
at a given depth, look the same in the 32×32 input. :func:`rtg.grasp.extract_crops` takes the window side
as ``crop_size``, so the planner scales the window with the focal length instead of resampling the image:

    crop_size = round(train_crop_size · fx / train_fx)

(e.g. 48 px at fx = 262.5 for a 320×240 camera, 192 px at fx = 1050 for 1280×960); the window is then
area-resampled to 32×32 as at training time. The grasp stays in the user's pixel coordinates, so no mapping
back is needed. The integer rounding changes the metric window by at most 0.5 / crop_size (≤ 1 % for
fx ≥ 262.5 px). Pixels must be nearly square (|fx / fy − 1| ≤ ``max_pixel_aspect_error``), and fx must give
a window of at least the network's 32 px input (fx ≥ 175 px for the defaults). At fx = train_fx the quality
function is exactly ``QualityModel.predict``. The crop is not scaled with the depth: the network takes the
gripper depth z as its second input, as in Dex-Net, and its training depths are 0.65–0.75 m camera distance.
"""

from __future__ import annotations

import functools
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from rtg.errors import ConfigError, InputError

__all__ = ["crop_size_for", "make_quality_fn", "resolve_model"]


def crop_size_for(K: np.ndarray, *, train_fx: float = 525.0, train_crop_size: int = 96,
                  max_pixel_aspect_error: float = 0.05, out_size: int = 32) -> int:
    """The full-resolution crop side for a camera, so the crop covers the training camera's metric window.

    Args:
        K: (3, 3) intrinsics, pixels.
        train_fx: focal length of the network's training camera, pixels.
        train_crop_size: side of the network's full-resolution training crop, pixels.
        max_pixel_aspect_error: largest accepted |fx / fy − 1|.
        out_size: the network's input side, pixels; the crop must be at least this large.

    Returns:
        ``round(train_crop_size · fx / train_fx)`` pixels.

    Raises:
        InputError: pixels too far from square, or a focal length too small for the network's input.
    """
    from rtg.camera import check_intrinsics

    K = check_intrinsics(K)
    fx, fy = float(K[0, 0]), float(K[1, 1])
    if abs(fx / fy - 1.0) > max_pixel_aspect_error:
        raise InputError(f"intrinsics: expected nearly square pixels (|fx/fy - 1| <= {max_pixel_aspect_error}), "
                         f"found fx={fx:g}, fy={fy:g}")
    size = int(round(train_crop_size * fx / train_fx))
    if size < out_size:
        min_fx = train_fx * (out_size - 0.5) / train_crop_size
        raise InputError(f"intrinsics: fx={fx:g} px gives a {size} px crop, smaller than the network's "
                         f"{out_size} px input; expected fx >= {min_fx:.0f} px")
    return size


def make_quality_fn(model: Any, depth: np.ndarray, crop_size: int, *, torch_threads: int | None = 1
                    ) -> Callable[[np.ndarray], np.ndarray]:
    """The batched GQ-CNN quality function on one depth image, with a camera-scaled crop.

    Args:
        model: a :class:`rtg.grasp_net.QualityModel`.
        depth: (H, W) float32 metres; holes (NaN, ≤ 0) are filled from the nearest valid pixel once here.
        crop_size: full-resolution crop side, pixels (:func:`crop_size_for`).
        torch_threads: torch CPU threads for each call (the process's setting is restored after it), or None
            to leave torch's setting. A search scores a few grasps at a time, where one thread is fastest:
            with torch's default (one thread per core) each call was many times slower on a busy machine
            (``BENCHMARKS.md``, "Planning on a user's image").

    Returns:
        ``f(grasps (N, 4) [u, v, z, θ]) -> (N,) float64`` success probabilities; equal to
        ``model.predict(depth, grasps)`` when ``crop_size`` is the training crop (96) and ``depth`` has no hole.
    """
    from rtg.grasp.crop import extract_crops, fill_depth_holes

    if torch_threads is not None and not (isinstance(torch_threads, int) and torch_threads >= 1):
        raise ConfigError(f"torch_threads: expected None or an int >= 1, found {torch_threads!r}")
    filled = fill_depth_holes(depth)
    out_size = int(model.image_size)

    def quality(grasps: np.ndarray) -> np.ndarray:
        grasps = np.asarray(grasps, dtype=np.float64)
        if len(grasps) == 0:
            return np.zeros(0)
        crops = extract_crops(filled, grasps, crop_size=crop_size, out_size=out_size)
        if torch_threads is None:
            return model.predict_crops(crops, grasps[:, 2])
        import torch

        before = torch.get_num_threads()
        torch.set_num_threads(torch_threads)
        try:
            return model.predict_crops(crops, grasps[:, 2])
        finally:
            torch.set_num_threads(before)

    return quality


@functools.lru_cache(maxsize=4)
def _load_model_cached(path: str, mtime: float) -> Any:
    from rtg.grasp_net.quality import QualityModel

    return QualityModel.load(path)


def resolve_model(model: Any) -> Any:
    """A loaded :class:`rtg.grasp_net.QualityModel` from None (the shipped checkpoint), a checkpoint path or a
    training run folder (its ``model_final.pt``), or a model; loads of the same unchanged file are cached.

    Raises:
        ConfigError: ``model`` is none of these; AssetError / CheckpointError: the file cannot be loaded.
    """
    if model is not None and not isinstance(model, (str, os.PathLike)):
        if not (hasattr(model, "predict_crops") and hasattr(model, "image_size")):
            raise ConfigError(f"model: expected None, a checkpoint path or a QualityModel, found "
                              f"{type(model).__name__}")
        return model
    if model is None:
        from rtg.grasp_net.quality import SHIPPED_CHECKPOINT
        from rtg.paths import data_path

        model = data_path(*SHIPPED_CHECKPOINT)
    p = Path(model)
    if p.is_dir():
        p = p / "model_final.pt"
    mtime = p.stat().st_mtime if p.is_file() else -1.0
    return _load_model_cached(str(p.resolve() if p.exists() else p), mtime)
