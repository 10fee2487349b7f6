"""Fixtures shared by the simulator tests."""

from __future__ import annotations

from collections.abc import Iterator

import pybullet
import pytest
from pybullet_utils.bullet_client import BulletClient


@pytest.fixture()
def client() -> Iterator[BulletClient]:
    """A fresh DIRECT PyBullet client, disconnected after the test."""
    c = BulletClient(connection_mode=pybullet.DIRECT)
    try:
        yield c
    finally:
        c.disconnect()
