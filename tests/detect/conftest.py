"""Shared synthetic scenes for the discovery tests (analytic ray casting: exact masks)."""

from __future__ import annotations

import numpy as np
import pytest

from rtg.colors import PALETTE
from rtg.detect.synthetic import Box, Cylinder, SyntheticFrame, SyntheticScene, render_scene


def gt_masks(frame: SyntheticFrame, n: int) -> list[np.ndarray]:
    return [frame.seg == i for i in range(n)]


def best_iou(mask: np.ndarray, dets) -> float:
    best = 0.0
    for d in dets:
        u = np.logical_or(mask, d.mask).sum()
        best = max(best, float(np.logical_and(mask, d.mask).sum() / u) if u else 0.0)
    return best


SEPARATE = (
    Box((0.0, -0.07), (0.05, 0.04, 0.06), 0.3, PALETTE["red"]),
    Cylinder((0.03, 0.06), 0.03, 0.08, PALETTE["blue"]),
    Box((-0.09, 0.02), (0.035, 0.06, 0.025), -0.5, PALETTE["green"]),
)


@pytest.fixture(scope="session")
def separate_scene() -> tuple[SyntheticScene, SyntheticFrame]:
    """Three separated objects (box, cylinder, flat box) of three colours, 320x240."""
    scene = SyntheticScene(shapes=SEPARATE)
    return scene, render_scene(scene)


@pytest.fixture(scope="session")
def touching_scene() -> tuple[SyntheticScene, SyntheticFrame]:
    """Two boxes of equal height touching face to face (no depth step between them), yellow and purple."""
    shapes = (
        Box((-0.02, 0.0), (0.04, 0.05, 0.05), 0.0, PALETTE["yellow"]),
        Box((0.02, 0.0), (0.04, 0.05, 0.05), 0.0, PALETTE["purple"]),
    )
    scene = SyntheticScene(shapes=shapes)
    return scene, render_scene(scene)
