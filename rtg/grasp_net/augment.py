"""Dex-Net 2.0 training augmentation of depth crops (applied in metres, before normalisation)."""

from __future__ import annotations

import numpy as np
import torch
import torch.nn.functional as F

__all__ = ["augment_batch"]


def augment_batch(
    images: torch.Tensor,
    rng: np.random.Generator,
    *,
    gamma_shape: float = 1000.0,
    gamma_scale: float = 0.001,
    noise_prob: float = 0.5,
    noise_std: float = 0.005,
    noise_grid: int = 8,
    flip_prob: float = 0.5,
    z: torch.Tensor | None = None,
) -> torch.Tensor | tuple[torch.Tensor, torch.Tensor]:
    """Augment a batch of depth crops (Dex-Net 2.0 / gqcnn's training-time noise).

    Per image: multiply by Gamma(shape, scale) noise (mean 1, std ≈ 3 %); with probability ``noise_prob``
    add correlated Gaussian noise (σ ``noise_std`` m drawn on a ``noise_grid`` × ``noise_grid`` grid,
    bicubically upsampled); with probability ``flip_prob`` each, flip left-right and up-down (both together
    is the 180° rotation). All flips keep a parallel-jaw grasp's meaning: the crop is symmetric about the
    grasp centre and the jaw axis stays the middle row.

    With ``z`` (the gripper depths, metres, from the same camera) the multiplicative factor scales them too:
    a depth-scale error of the camera moves the surface and the gripper depth computed from it together, so
    the depth of the jaws *below* the surface — what decides the label — keeps its meaning. Without ``z``
    (Dex-Net's recipe) a 3 % factor shifts a crop at 0.7 m by about 2 cm against an unchanged z, about the
    range of the gripper depths themselves ([0.005, 0.05] m below the surface).

    Args:
        images: (B, 1, S, S) float32 depth crops, metres.
        rng: the source of randomness (same generator state → same output, with or without ``z``).
        z: optional (B, 1) or (B,) float32 gripper depths, metres.

    Returns:
        (B, 1, S, S) float32, a new tensor; with ``z``: (images, z · factor), z a new tensor of z's shape.
    """
    b, _, s, _ = images.shape
    mult = torch.from_numpy(rng.gamma(gamma_shape, gamma_scale, size=(b, 1, 1, 1)).astype(np.float32))
    out = images * mult.to(images.device)
    use_noise = rng.random(b) < noise_prob
    grid = rng.normal(0.0, noise_std, size=(b, 1, noise_grid, noise_grid)).astype(np.float32)
    if use_noise.any():
        noise = F.interpolate(torch.from_numpy(grid), size=(s, s), mode="bicubic", align_corners=False)
        noise[torch.from_numpy(~use_noise)] = 0.0
        out = out + noise.to(images.device)
    flip_lr = torch.from_numpy(rng.random(b) < flip_prob).to(images.device)
    flip_ud = torch.from_numpy(rng.random(b) < flip_prob).to(images.device)
    out = torch.where(flip_lr[:, None, None, None], out.flip(3), out)
    out = torch.where(flip_ud[:, None, None, None], out.flip(2), out)
    if z is None:
        return out
    return out, z * mult.reshape((b,) + (1,) * (z.dim() - 1)).to(z.device)
