"""Small optimal-control test problems: a 3-D point mass with drag and a damped pendulum.

Both are :class:`rtg.trajectory.Dynamics` for the iLQR and shooting tests; the pendulum is the nonlinear one.
"""

from __future__ import annotations

import numpy as np

from rtg.trajectory import Dynamics, LinearDynamics

__all__ = ["point_mass", "Pendulum"]


def point_mass(dt: float = 0.01, drag: float = 0.5) -> LinearDynamics:
    """3-D point mass [x, ẋ] with linear drag, explicit Euler: 6-D state, 3-D force control."""
    A = np.eye(6)
    A[:3, 3:] = dt * np.eye(3)
    A[3:, 3:] -= dt * drag * np.eye(3)
    B = np.zeros((6, 3))
    B[3:] = dt * np.eye(3)
    return LinearDynamics(A, B)


class Pendulum(Dynamics):
    """Damped pendulum θ̈ = −(g/l) sin θ − b θ̇ + u, explicit Euler; state [θ, θ̇], control [u]."""

    nx, nu = 2, 1

    def __init__(self, dt: float = 0.05) -> None:
        self.dt = dt

    def step(self, x: np.ndarray, u: np.ndarray, t: int) -> np.ndarray:
        th, om = x[..., 0], x[..., 1]
        acc = -9.81 * np.sin(th) - 0.1 * om + u[..., 0]
        return np.stack([th + self.dt * om, om + self.dt * acc], axis=-1)

    def jacobians(self, X: np.ndarray, U: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        T = U.shape[0]
        fx = np.zeros((T, 2, 2))
        fx[:, 0, 0] = 1.0
        fx[:, 0, 1] = self.dt
        fx[:, 1, 0] = -self.dt * 9.81 * np.cos(X[:-1, 0])
        fx[:, 1, 1] = 1.0 - 0.1 * self.dt
        fu = np.zeros((T, 2, 1))
        fu[:, 1, 0] = self.dt
        return fx, fu
