"""Fixtures of the benchmark tests."""

from __future__ import annotations

import numpy as np
import pytest


@pytest.fixture
def rng() -> np.random.Generator:
    """The trajectory tests' generator (the shooting tests came from there)."""
    return np.random.default_rng(1234)
