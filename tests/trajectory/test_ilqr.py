"""iLQR against independent references: the Riccati LQR, a condensed QP, scipy's bounded optimiser."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import minimize

from rtg.errors import ConfigError, TrajectoryError
from rtg.testing.dynamics import Pendulum, point_mass
from rtg.trajectory import (
    ILQR,
    Cost,
    CostDerivatives,
    Dynamics,
    ILQRConfig,
    LinearDynamics,
    QuadraticCost,
    SphereObstacleCost,
    box_qp,
)

T = 60


def _riccati(A, B, Q, R, Qf, T):
    """Textbook backward Riccati recursion for x' = Ax + Bu, cost ½Σ xᵀQx + uᵀRu + ½x_TᵀQf x_T."""
    P = Qf.copy()
    K = np.zeros((T, B.shape[1], A.shape[0]))
    for t in range(T - 1, -1, -1):
        K[t] = -np.linalg.solve(R + B.T @ P @ B, B.T @ P @ A)
        P = Q + A.T @ P @ A + A.T @ P @ B @ K[t]
    return K


def _condensed(dyn: LinearDynamics, cost: QuadraticCost, x0: np.ndarray, T: int):
    """J(U) = ½ UᵀHU + gᵀU + const by stacking the rollout X = Φ x0 + Γ U + offsets (dense)."""
    nx, nu = dyn.nx, dyn.nu
    Gam = np.zeros((T + 1, nx, T, nu))
    base = dyn.rollout(x0, np.zeros((T, nu)))
    for t in range(T):
        for i in range(nu):
            U = np.zeros((T, nu))
            U[t, i] = 1.0
            Gam[:, :, t, i] = dyn.rollout(x0, U) - base
    Gm = Gam.reshape((T + 1) * nx, T * nu)
    Qbig = np.zeros(((T + 1) * nx, (T + 1) * nx))
    for t in range(T):
        Qbig[t * nx : (t + 1) * nx, t * nx : (t + 1) * nx] = cost.Q if cost.Q.ndim == 2 else cost.Q[t]
    Qbig[T * nx :, T * nx :] = cost.Qf
    Rbig = np.kron(np.eye(T), cost.R)
    xr = np.broadcast_to(cost.x_ref, (T + 1, nx)).reshape(-1)
    ur = np.broadcast_to(cost.u_ref, (T, nu)).reshape(-1)
    H = Gm.T @ Qbig @ Gm + Rbig
    g = Gm.T @ Qbig @ (base.reshape(-1) - xr) - Rbig @ ur
    return H, g


def _lq(rng):
    dyn = point_mass()
    Q = np.diag([1.0, 2.0, 3.0, 0.1, 0.1, 0.1])
    R = 0.01 * np.eye(3)
    Qf = 100.0 * np.eye(6)
    return dyn, Q, R, Qf, rng.normal(size=6)


def test_lq_equals_riccati_in_one_iteration(rng):
    dyn, Q, R, Qf, x0 = _lq(rng)
    res = ILQR(dyn, QuadraticCost(Q, R, Qf), T).solve(x0)  # default config: μ starts at 0 (Crocoddyl-like)
    K_ref = _riccati(dyn.A[0], dyn.B[0], Q, R, Qf, T)
    assert res.converged and res.iterations == 1
    np.testing.assert_allclose(res.K, K_ref, atol=1e-8)
    x, U_ref = x0.copy(), []
    for t in range(T):
        U_ref.append(K_ref[t] @ x)
        x = dyn.A[0] @ x + dyn.B[0] @ U_ref[-1]
    np.testing.assert_allclose(res.U, np.array(U_ref), atol=1e-8)
    np.testing.assert_allclose(res.k, 0.0, atol=1e-8)
    # Σ = Q_uu⁻¹ = (R + BᵀP_{t+1}B)⁻¹, positive definite
    assert np.all(np.linalg.eigvalsh(res.Sigma) > 0)


def test_affine_time_varying_lq_equals_condensed_qp(rng):
    nx, nu = 6, 3
    base = point_mass()
    A = base.A[0] + 0.01 * rng.normal(size=(T, nx, nx))
    B = base.B[0] + 0.01 * rng.normal(size=(T, nx, nu))
    c = 0.01 * rng.normal(size=(T, nx))
    dyn = LinearDynamics(A, B, c)
    M = rng.normal(size=(T, nx, nx))
    cost = QuadraticCost(
        M @ np.swapaxes(M, 1, 2) / nx + 0.1 * np.eye(nx),
        0.05 * np.eye(nu),
        50.0 * np.eye(nx),
        x_ref=rng.normal(size=(T + 1, nx)),
        u_ref=rng.normal(size=nu),
    )
    x0 = rng.normal(size=nx)
    res = ILQR(dyn, cost, T).solve(x0, rng.normal(size=(T, nu)))
    H, g = _condensed(dyn, cost, x0, T)
    U_ref = np.linalg.solve(H, -g).reshape(T, nu)
    assert res.converged and res.iterations == 1
    np.testing.assert_allclose(res.U, U_ref, atol=1e-8)
    assert res.cost == pytest.approx(cost.value(dyn.rollout(x0, U_ref), U_ref), rel=1e-12)


def test_tassa_schedule_still_reaches_lqr(rng):
    dyn, Q, R, Qf, x0 = _lq(rng)
    res = ILQR(dyn, QuadraticCost(Q, R, Qf), T, ILQRConfig(mu_init=1.0)).solve(x0)
    assert res.converged and res.iterations > 1  # μ = 1 first (Tassa 2012): several regularised steps
    np.testing.assert_allclose(res.K, _riccati(dyn.A[0], dyn.B[0], Q, R, Qf, T), atol=1e-8)
    assert np.all(np.diff(res.cost_history) <= 0)


def test_linear_rollouts_match_the_generic_step_loop(rng):
    """LinearDynamics' augmented one-product rollouts against Dynamics' step-by-step reference loops."""
    base = point_mass()
    dyn = LinearDynamics(
        base.A[0] + 0.01 * rng.normal(size=(T, 6, 6)), base.B[0] + 0.1 * rng.normal(size=(T, 6, 3)),
        0.01 * rng.normal(size=(T, 6)),
    )
    x0, U = rng.normal(size=6), rng.normal(size=(T, 3))
    X_ref = Dynamics.rollout(dyn, x0, U)
    np.testing.assert_allclose(dyn.rollout(x0, U), X_ref, rtol=1e-12, atol=1e-12)
    K, k = 0.1 * rng.normal(size=(T, 3, 6)), rng.normal(size=(T, 3))
    alphas = np.array([1.0, 0.3, 0.01])
    Xs, Us = dyn.rollout_policy(x0, X_ref, U, K, k, alphas)
    Xg, Ug = Dynamics.rollout_policy(dyn, x0, X_ref, U, K, k, alphas)
    np.testing.assert_allclose(Xs, Xg, rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(Us, Ug, rtol=1e-10, atol=1e-10)
    assert Xs.shape == (3, T + 1, 6) and Us.shape == (3, T, 3)


def test_regularised_sweep_matches_unregularised_at_mu_zero_limit(rng):
    """The μ > 0 sweep (Tassa's value update) with a tiny μ gives the μ = 0 (Schur complement) gains."""
    dyn, Q, R, Qf, x0 = _lq(rng)
    solver = ILQR(dyn, QuadraticCost(Q, R, Qf), T)
    U = rng.normal(size=(T, 3))
    solver._linearise(dyn.rollout(x0, U), U)
    assert solver._backward(0.0, U, None)
    G0 = solver._G.copy()
    assert solver._backward(1e-12, U, None)
    np.testing.assert_allclose(solver._G, G0, rtol=1e-7, atol=1e-9)


def _obstacle_problem():
    dyn = point_mass(dt=0.02)
    goal = np.array([1.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    quad = QuadraticCost(np.zeros((6, 6)), 1e-3 * np.eye(3), 1e3 * np.eye(6), x_ref=goal)
    sphere = SphereObstacleCost([[0.5, 0.02, 0.0]], [0.15], weight=1e3, margin=0.0)
    return dyn, quad + sphere, np.zeros(6)


def test_cost_never_increases_on_nonlinear_problems():
    dyn, cost, x0 = _obstacle_problem()
    res = ILQR(dyn, cost, 80).solve(x0)
    assert res.iterations >= 3
    assert np.all(np.diff(res.cost_history) <= 1e-12 * abs(res.cost_history[0]))
    d = np.linalg.norm(res.X[:, :3] - [0.5, 0.02, 0.0], axis=1)
    assert d.min() > 0.14  # went around the sphere (penalty, small violation allowed)
    pend = Pendulum()
    cost_p = QuadraticCost(np.diag([0.0, 0.0]), 0.01 * np.eye(1), np.diag([100.0, 10.0]), x_ref=np.array([np.pi, 0.0]))
    res_p = ILQR(pend, cost_p, 80).solve(np.zeros(2), np.zeros((80, 1)))
    assert np.all(np.diff(res_p.cost_history) <= 1e-12 * res_p.cost_history[0])
    assert res_p.converged and abs(res_p.X[-1, 0] - np.pi) < 0.05  # swung up


def test_pendulum_jacobians_match_finite_differences(rng):
    pend = Pendulum()
    X, U = rng.normal(size=(6, 2)), rng.normal(size=(5, 1))
    fx, fu = pend.jacobians(X, U)
    h = 1e-6
    for t in range(5):
        for i in range(2):
            e = np.zeros(2)
            e[i] = h
            fd = (pend.step(X[t] + e, U[t], t) - pend.step(X[t] - e, U[t], t)) / (2 * h)
            np.testing.assert_allclose(fx[t, :, i], fd, atol=1e-7)
        fd_u = (pend.step(X[t], U[t] + h, t) - pend.step(X[t], U[t] - h, t)) / (2 * h)
        np.testing.assert_allclose(fu[t, :, 0], fd_u, atol=1e-7)


def test_box_limits_match_bounded_reference(rng):
    dyn, Q, R, Qf, x0 = _lq(rng)
    x0 = 3.0 * x0
    cost = QuadraticCost(Q, R, Qf)
    lim = 2.0
    res = ILQR(dyn, cost, T, ILQRConfig(u_min=(-lim,) * 3, u_max=(lim,) * 3)).solve(x0)
    assert np.all(np.abs(res.U) <= lim + 1e-12)
    assert np.any(np.abs(res.U) > lim - 1e-6)  # the box is active
    H, g = _condensed(dyn, cost, x0, T)
    ref = minimize(
        lambda u: 0.5 * u @ H @ u + g @ u,
        np.zeros(T * 3),
        jac=lambda u: H @ u + g,
        method="L-BFGS-B",
        bounds=[(-lim, lim)] * (T * 3),
        options={"ftol": 1e-15, "gtol": 1e-12, "maxiter": 5000},
    )
    const = cost.value(dyn.rollout(x0, np.zeros((T, 3))), np.zeros((T, 3)))
    assert res.cost == pytest.approx(ref.fun + const, rel=1e-6)
    assert res.converged


def test_box_qp_against_bounded_reference(rng):
    for _ in range(20):
        M = rng.normal(size=(4, 4))
        H = M @ M.T + 0.1 * np.eye(4)
        g = 3 * rng.normal(size=4)
        lo, hi = -np.ones(4), np.ones(4)
        x, free = box_qp(H, g, lo, hi, np.zeros(4))
        def f(u, H=H, g=g):
            return 0.5 * u @ H @ u + g @ u, H @ u + g

        ref = minimize(f, np.zeros(4), jac=True, method="L-BFGS-B", bounds=[(-1, 1)] * 4,
                       options={"ftol": 1e-15, "gtol": 1e-12})
        assert 0.5 * x @ H @ x + g @ x <= ref.fun + 1e-9
        assert np.all(free == ((x > lo + 1e-9) & (x < hi - 1e-9)) | free)


def test_warm_start_converges_immediately(rng):
    dyn, cost, x0 = _obstacle_problem()
    solver = ILQR(dyn, cost, 80)
    res = solver.solve(x0)
    again = solver.solve(x0, res.U)
    assert again.iterations <= 2
    assert again.cost == pytest.approx(res.cost, rel=1e-8)
    # the returned policy reproduces the nominal from the nominal
    for t in (0, 10, 79):
        np.testing.assert_allclose(res.control(res.X[t], t) - res.k[t], res.U[t], atol=1e-12)


class _LyingCost(Cost):
    """A quadratic cost whose reported gradient has the wrong sign: no step can reduce it."""

    def __init__(self, inner: QuadraticCost) -> None:
        self.inner = inner

    def value(self, X, U):
        return self.inner.value(X, U)

    def derivatives(self, X, U) -> CostDerivatives:
        d = self.inner.derivatives(X, U)
        d.l_x, d.l_u = -d.l_x, -d.l_u
        return d


def test_cannot_reduce_cost_returns_reason_not_nan(rng):
    dyn, Q, R, Qf, x0 = _lq(rng)
    res = ILQR(dyn, _LyingCost(QuadraticCost(Q, R, Qf)), T).solve(x0)
    assert not res.converged
    assert "mu_max" in res.reason
    for a in (res.X, res.U, res.K, res.k, res.Sigma):
        assert np.all(np.isfinite(a))
    assert res.cost == pytest.approx(res.cost_history[0])


def test_bad_input(rng):
    dyn, Q, R, Qf, x0 = _lq(rng)
    cost = QuadraticCost(Q, R, Qf)
    for horizon in (0, -3):
        with pytest.raises(TrajectoryError, match="horizon"):
            ILQR(dyn, cost, horizon)
    solver = ILQR(dyn, cost, T)
    with pytest.raises(TrajectoryError, match="x0"):
        solver.solve(np.zeros(5))
    with pytest.raises(TrajectoryError, match="x0"):
        solver.solve(np.full(6, np.nan))
    with pytest.raises(TrajectoryError, match="U0"):
        solver.solve(x0, np.zeros((T, 2)))
    with pytest.raises(TrajectoryError, match="U0"):
        solver.solve(x0, np.full((T, 3), np.inf))
    with pytest.raises(TrajectoryError, match="B"):
        LinearDynamics(np.eye(6), np.zeros((5, 3)))
    with pytest.raises(TrajectoryError, match="length"):
        LinearDynamics(np.zeros((10, 6, 6)), np.zeros((9, 6, 3)))
    with pytest.raises(TrajectoryError, match="exceeds"):
        small = QuadraticCost(np.eye(2), np.eye(1), np.eye(2))
        ILQR(LinearDynamics(np.zeros((10, 2, 2)), np.zeros((10, 2, 1))), small, 11)
    with pytest.raises(TrajectoryError, match="not finite"):
        unstable = LinearDynamics(1e200 * np.eye(2), np.ones((2, 1)))
        ILQR(unstable, QuadraticCost(np.eye(2), np.eye(1), np.eye(2)), 5).solve(np.ones(2))
    with pytest.raises(ConfigError, match="mu_factor"):
        ILQRConfig(mu_factor=1.0)
    with pytest.raises(ConfigError, match="alphas"):
        ILQRConfig(alphas=(0.5, 1.0))
    with pytest.raises(ConfigError, match="u_m"):
        ILQRConfig(u_min=(1.0,), u_max=(0.0,))
    with pytest.raises(TrajectoryError, match="u_min"):
        ILQR(dyn, cost, T, ILQRConfig(u_min=(-1.0,), u_max=(1.0,)))
