"""Fixtures for the grasp_net tests."""

from __future__ import annotations

from pathlib import Path

import pytest

from rtg.testing.datasets import make_dataset


@pytest.fixture
def small_h5(tmp_path: Path) -> Path:
    return make_dataset(tmp_path / "small.h5")
