"""Write an :class:`~rtg.sim.types.Observation` to image files (for people to look at)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from rtg.sim.types import Observation

__all__ = ["save_observation", "colorize_depth", "colorize_seg"]


def colorize_depth(depth: np.ndarray) -> np.ndarray:
    """(H, W) metres → (H, W, 3) uint8 BGR false colour (near = warm), robust to outliers and holes."""
    import cv2

    d = np.asarray(depth, dtype=np.float64)
    valid = np.isfinite(d) & (d > 0)
    if not valid.any():
        return np.zeros((*d.shape, 3), np.uint8)
    lo, hi = np.percentile(d[valid], [1, 99])
    n = np.clip((d - lo) / max(hi - lo, 1e-6), 0, 1)
    img = cv2.applyColorMap((255 * (1 - n)).astype(np.uint8), cv2.COLORMAP_TURBO)
    img[~valid] = 0
    return img


def colorize_seg(seg: np.ndarray) -> np.ndarray:
    """(H, W) object ids (−1 background) → (H, W, 3) uint8 BGR, a fixed colour per id."""
    rng = np.random.default_rng(12345)
    lut = rng.integers(64, 256, size=(256, 3), dtype=np.uint8)
    out = np.zeros((*seg.shape, 3), np.uint8)
    m = seg >= 0
    out[m] = lut[seg[m] % 256]
    return out


def save_observation(obs: Observation, out: Path) -> list[Path]:
    """Write ``rgb.png``, ``depth.png`` (false colour), ``depth.npy`` (metres) and ``seg.png`` into ``out``."""
    import cv2

    out.mkdir(parents=True, exist_ok=True)
    paths = [out / "rgb.png", out / "depth.png", out / "seg.png", out / "depth.npy"]
    cv2.imwrite(str(paths[0]), obs.rgb[..., ::-1])
    cv2.imwrite(str(paths[1]), colorize_depth(obs.depth))
    cv2.imwrite(str(paths[2]), colorize_seg(obs.seg))
    np.save(paths[3], obs.depth)
    return paths
