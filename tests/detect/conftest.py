"""Fixtures of the discovery tests: synthetic scenes (analytic ray casting: exact masks, rtg.testing)."""

from __future__ import annotations

import pytest

from rtg.colors import PALETTE
from rtg.testing.synthetic_scenes import SEPARATE, Box, SyntheticFrame, SyntheticScene, render_scene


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
