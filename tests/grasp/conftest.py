"""Fixtures for rtg.grasp tests."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from rtg.testing.pybullet_scenes import Scene, make_scene


@pytest.fixture(scope="module")
def scene() -> Iterator[Scene]:
    s = make_scene()
    try:
        yield s
    finally:
        s.client.disconnect()
