"""Direct single shooting: the second trajectory optimiser the benchmark compares the iLQR with.

The controls U (T, nu) are the decision variables of ``scipy.optimize.minimize`` (L-BFGS-B, optional control
box as bounds); J(U) is evaluated by a rollout and its gradient by the adjoint (reverse) recursion
λ_T = l_x,T, λ_t = l_x,t + f_x,tᵀ λ_{t+1}, ∂J/∂u_t = l_u,t + f_u,tᵀ λ_{t+1}, with the Jacobians of the whole
horizon evaluated at once.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize

from rtg.errors import TrajectoryError
from rtg.trajectory.costs import Cost
from rtg.trajectory.dynamics import Dynamics

__all__ = ["ShootingResult", "shooting_gradient", "solve_shooting"]


@dataclass
class ShootingResult:
    """Result of :func:`solve_shooting`.

    Attributes:
        X: (T+1, nx) states. U: (T, nu) controls. cost: J(X, U).
        iterations: L-BFGS-B iterations. evaluations: cost-and-gradient evaluations.
        converged: scipy's success flag. reason: scipy's message. solve_time: wall-clock s.
    """

    X: np.ndarray
    U: np.ndarray
    cost: float
    iterations: int
    evaluations: int
    converged: bool
    reason: str
    solve_time: float


def shooting_gradient(dynamics: Dynamics, cost: Cost, x0: np.ndarray, U: np.ndarray) -> tuple[float, np.ndarray]:
    """J(U) and ∂J/∂U (T, nu) by a rollout and the adjoint recursion."""
    X = dynamics.rollout(x0, U)
    J = float(cost.value(X, U))
    l_x, l_u = cost.gradients(X, U)
    fx, fu = dynamics.jacobians(X, U)
    fxT = np.swapaxes(fx, 1, 2)
    T = U.shape[0]
    lam = np.empty_like(l_x)
    lam[T] = l_x[T]
    for t in range(T - 1, 0, -1):
        lam[t] = l_x[t] + fxT[t] @ lam[t + 1]
    g = l_u + np.einsum("tij,ti->tj", fu, lam[1:])
    return J, g


def solve_shooting(
    dynamics: Dynamics,
    cost: Cost,
    horizon: int,
    x0: np.ndarray,
    U0: np.ndarray | None = None,
    *,
    u_min: np.ndarray | None = None,
    u_max: np.ndarray | None = None,
    max_iterations: int = 2000,
    tol: float = 1e-12,
) -> ShootingResult:
    """Minimise J over the controls with L-BFGS-B and the adjoint gradient.

    Args:
        dynamics, cost, horizon: the problem, as for :class:`rtg.trajectory.ILQR`.
        x0: (nx,) initial state. U0: (T, nu) initial controls (zeros when None).
        u_min, u_max: (nu,) control box or None.
        max_iterations: L-BFGS-B iterations at most. tol: its ``ftol`` and ``gtol``.

    Raises:
        TrajectoryError: bad horizon or shapes.
    """
    if horizon <= 0:
        raise TrajectoryError(f"solve_shooting horizon: expected ≥ 1, found {horizon}")
    nu = dynamics.nu
    x0 = np.asarray(x0, dtype=np.float64)
    if x0.shape != (dynamics.nx,) or not np.all(np.isfinite(x0)):
        raise TrajectoryError(f"solve_shooting x0: expected finite ({dynamics.nx},), found {x0.shape}")
    U0 = np.zeros((horizon, nu)) if U0 is None else np.asarray(U0, dtype=np.float64)
    if U0.shape != (horizon, nu):
        raise TrajectoryError(f"solve_shooting U0: expected ({horizon}, {nu}), found {U0.shape}")
    bounds = None
    if u_min is not None:
        lo = np.broadcast_to(np.asarray(u_min, float), (horizon, nu)).reshape(-1)
        hi = np.broadcast_to(np.asarray(u_max, float), (horizon, nu)).reshape(-1)
        bounds = list(zip(lo, hi))
    n_eval = 0

    def fun(u: np.ndarray) -> tuple[float, np.ndarray]:
        nonlocal n_eval
        n_eval += 1
        J, g = shooting_gradient(dynamics, cost, x0, u.reshape(horizon, nu))
        return J, g.reshape(-1)

    t0 = time.perf_counter()
    res = minimize(
        fun,
        U0.reshape(-1),
        jac=True,
        method="L-BFGS-B",
        bounds=bounds,
        options={"maxiter": max_iterations, "ftol": tol, "gtol": tol, "maxcor": 20},
    )
    elapsed = time.perf_counter() - t0
    U = res.x.reshape(horizon, nu)
    X = dynamics.rollout(x0, U)
    return ShootingResult(
        X=X,
        U=U,
        cost=float(cost.value(X, U)),
        iterations=int(res.nit),
        evaluations=n_eval,
        converged=bool(res.success),
        reason=str(res.message),
        solve_time=elapsed,
    )
