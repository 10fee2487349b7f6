"""Direct shooting: adjoint gradient against finite differences; same optimum as the iLQR."""

from __future__ import annotations

import numpy as np
import pytest

from rtg.bench.trajectory_shooting import shooting_gradient, solve_shooting
from rtg.testing.dynamics import Pendulum, point_mass
from rtg.trajectory import ILQR, QuadraticCost, SphereObstacleCost


def test_adjoint_gradient_matches_finite_differences(rng):
    dyn = point_mass()
    cost = QuadraticCost(np.eye(6), 0.1 * np.eye(3), 10 * np.eye(6), x_ref=rng.normal(size=6)) + SphereObstacleCost(
        [[0.0, 0.0, 0.0]], [0.5], weight=10.0
    )
    x0 = np.array([0.1, 0.05, 0.0, 1.0, 0.0, 0.0])
    U = rng.normal(size=(12, 3))
    _, g = shooting_gradient(dyn, cost, x0, U)
    h = 1e-6
    fd = np.zeros_like(U)
    for idx in np.ndindex(U.shape):
        Up, Um = U.copy(), U.copy()
        Up[idx] += h
        Um[idx] -= h
        fd[idx] = (cost.value(dyn.rollout(x0, Up), Up) - cost.value(dyn.rollout(x0, Um), Um)) / (2 * h)
    np.testing.assert_allclose(g, fd, atol=1e-6, rtol=1e-6)
    pend = Pendulum()
    cp = QuadraticCost(np.eye(2), np.eye(1), np.eye(2))
    Up = rng.normal(size=(8, 1))
    _, gp = shooting_gradient(pend, cp, np.array([0.3, 0.0]), Up)
    fdp = np.array(
        [
            (cp.value(pend.rollout(np.array([0.3, 0.0]), Up + h * e), Up + h * e)
             - cp.value(pend.rollout(np.array([0.3, 0.0]), Up - h * e), Up - h * e)) / (2 * h)
            for e in np.eye(8)[:, :, None]
        ]
    )
    np.testing.assert_allclose(gp[:, 0], fdp, atol=1e-6)


def test_shooting_reaches_the_lqr_optimum(rng):
    dyn = point_mass()
    cost = QuadraticCost(np.eye(6), 0.01 * np.eye(3), 100 * np.eye(6))
    x0 = rng.normal(size=6)
    ref = ILQR(dyn, cost, 40).solve(x0)
    sh = solve_shooting(dyn, cost, 40, x0)
    assert sh.cost == pytest.approx(ref.cost, rel=1e-6)
    bounded = solve_shooting(dyn, cost, 40, x0, u_min=-np.ones(3), u_max=np.ones(3))
    assert np.all(np.abs(bounded.U) <= 1 + 1e-12) and bounded.cost >= ref.cost
