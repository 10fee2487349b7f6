"""Plain result types of :mod:`rtg.trajectory`."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Trajectory"]


@dataclass(frozen=True, eq=False)
class Trajectory:
    """A Cartesian TCP trajectory sampled at times t (world frame, metres, seconds).

    Attributes:
        t: (N,) float64 sample times, s, starting at 0.
        x: (N, 3) float64 positions, m.
        xd: (N, 3) float64 velocities, m/s.
        xdd: (N, 3) float64 accelerations, m/s².
        q: (N, 4) float64 orientations as unit quaternions (x, y, z, w), or None when not planned.
        s: (N,) float64 canonical phase (1 → 0), or None for generators without a phase.
    """

    t: np.ndarray
    x: np.ndarray
    xd: np.ndarray
    xdd: np.ndarray
    q: np.ndarray | None = None
    s: np.ndarray | None = None

    def __len__(self) -> int:
        return int(self.t.shape[0])

    @property
    def duration(self) -> float:
        """Last sample time minus the first, s."""
        return float(self.t[-1] - self.t[0])
