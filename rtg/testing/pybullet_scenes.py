"""A PyBullet test scene for the grasp tests: a fresh DIRECT client with simple collision bodies.

Positions and sizes in metres, world frame (z up). The caller owns the client: ``scene.client.disconnect()``.
"""

from __future__ import annotations

from dataclasses import dataclass

import pybullet
from pybullet_utils.bullet_client import BulletClient

__all__ = [
    "SPHERE_R",
    "SPHERE_C",
    "BOX_HALF",
    "BOX_C",
    "WIDE_HALF",
    "WIDE_C",
    "TABLE_TOP",
    "TABLE_C",
    "Scene",
    "make_scene",
]

SPHERE_R = 0.03
SPHERE_C = (0.0, 0.0, 0.5)
BOX_HALF = (0.02, 0.025, 0.03)
BOX_C = (0.5, 0.0, 0.5)
WIDE_HALF = (0.03, 0.05, 0.03)
WIDE_C = (-0.5, 0.0, 0.5)
TABLE_TOP = 0.40
TABLE_C = (0.0, 2.0, TABLE_TOP - 0.05)  # away from the other bodies, top at z = 0.40


@dataclass
class Scene:
    """The client and the body ids of :func:`make_scene`."""

    client: BulletClient
    sphere: int
    box: int
    wide: int
    table: int


def make_scene() -> Scene:
    """A new DIRECT client with a sphere, a 4 x 5 x 6 cm box, a 6 x 10 x 6 cm box and a table slab."""
    client = BulletClient(connection_mode=pybullet.DIRECT)
    sphere = client.createMultiBody(
        0.1, client.createCollisionShape(pybullet.GEOM_SPHERE, radius=SPHERE_R), basePosition=SPHERE_C
    )
    box = client.createMultiBody(
        0.1, client.createCollisionShape(pybullet.GEOM_BOX, halfExtents=BOX_HALF), basePosition=BOX_C
    )
    wide = client.createMultiBody(
        0.1, client.createCollisionShape(pybullet.GEOM_BOX, halfExtents=WIDE_HALF), basePosition=WIDE_C
    )
    table = client.createMultiBody(
        0, client.createCollisionShape(pybullet.GEOM_BOX, halfExtents=[0.5, 0.5, 0.05]), basePosition=TABLE_C
    )
    return Scene(client, sphere, box, wide, table)
