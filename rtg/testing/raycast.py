"""Ray-cast extents of a body: a reference for the sizes the simulator's assets claim."""

from __future__ import annotations

import numpy as np
from pybullet_utils.bullet_client import BulletClient


def ray_extent(client: BulletClient, body: int, centre: np.ndarray, half: float, n: int) -> np.ndarray:
    """(2, 3) min / max of the surface PyBullet's ray casts see, from n × n grids of rays along ±x, ±y, ±z.

    Args:
        client: the client holding the body.
        body: its unique id.
        centre: (3,) centre of the grids, metres, world frame.
        half: half side of each grid, metres (spacing 2 · half / (n − 1)).
        n: rays per grid side.
    """
    g = np.linspace(-half, half, n)
    a, b = (m.ravel() for m in np.meshgrid(g, g))
    lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
    for axis in range(3):
        others = [i for i in range(3) if i != axis]
        for sign in (1.0, -1.0):
            start = np.tile(centre, (len(a), 1))
            start[:, others[0]] += a
            start[:, others[1]] += b
            end = start.copy()
            start[:, axis] += sign * 0.2
            end[:, axis] -= sign * 0.2
            pts = np.array([h[3] for h in client.rayTestBatch(start.tolist(), end.tolist()) if h[0] == body])
            assert len(pts) > 0, "no ray hit the body"
            if sign > 0:
                hi[axis] = pts[:, axis].max()
            else:
                lo[axis] = pts[:, axis].min()
    return np.stack([lo, hi])
