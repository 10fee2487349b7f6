"""Slow reference implementations that the tests compare the fast library code against.

:func:`lrn_reference` is local response normalisation written from its definition (TensorFlow convention, as
used by gqcnn), one channel at a time: ``y_c = x_c / (bias + α Σ_{|c'−c| ≤ r} x_{c'}²)^β``; the reference of
:class:`rtg.grasp_net.models.FastLRN`. Importing this module imports torch.
"""

from __future__ import annotations

import torch

__all__ = ["lrn_reference"]


def lrn_reference(
    x: torch.Tensor, radius: int = 2, alpha: float = 2e-5, beta: float = 0.75, bias: float = 1.0
) -> torch.Tensor:
    """LRN by its definition, one channel at a time (slow).

    Args:
        x: (B, C, H, W) float activations.
        radius: half window in channels.
        alpha: scale of the squared sum (not divided by the window size).
        beta: exponent.
        bias: additive constant.

    Returns:
        (B, C, H, W), same dtype as ``x``.
    """
    c = x.shape[1]
    out = torch.empty_like(x)
    for i in range(c):
        lo, hi = max(0, i - radius), min(c, i + radius + 1)
        s = (x[:, lo:hi] ** 2).sum(dim=1)
        out[:, i] = x[:, i] / (bias + alpha * s) ** beta
    return out
