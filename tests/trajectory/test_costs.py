"""Cost terms: every derivative against central finite differences; batching; bad input."""

from __future__ import annotations

import numpy as np
import pytest

from rtg.errors import TrajectoryError
from rtg.trajectory import costs

T, NX, NU = 4, 6, 3


def _trajectory(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    # one position inside / near each constraint so that every penalty is active (away from its kinks)
    P = np.array(
        [
            [0.53, 0.52, 0.43],  # inside sphere 0
            [0.58, 0.52, 0.45],  # inside the box, nearest the +x face
            [0.615, 0.56, 0.43],  # outside the box within its margin, two axes active
            [0.30, 0.70, 0.38],  # outside the workspace, below the table margin
            [0.42, 0.58, 0.46],  # inside sphere 1
        ]
    )
    P += rng.uniform(-1e-3, 1e-3, P.shape)
    V = rng.normal(0.0, 1.2, (T + 1, 3))
    return np.concatenate([P, V], axis=1), rng.normal(size=(T, NU))


def _terms(gauss_newton: bool) -> dict[str, object]:
    rngq = np.random.default_rng(5)
    M = rngq.normal(size=(T, NX, NX))
    return {
        "quadratic": costs.QuadraticCost(
            M @ np.swapaxes(M, 1, 2),
            np.diag([0.1, 0.2, 0.3]),
            5.0 * np.eye(NX),
            x_ref=rngq.normal(size=(T + 1, NX)),
            u_ref=rngq.normal(size=NU),
        ),
        "table": costs.table_cost(0.40, margin=0.03, weight=50.0),
        "workspace": costs.workspace_cost([0.35, 0.35, 0.0], [0.65, 0.65, 1.0], weight=30.0),
        "spheres": costs.SphereObstacleCost([[0.5, 0.5, 0.42], [0.4, 0.6, 0.45]], [0.1, 0.08], weight=20.0, margin=0.01,
                                            gauss_newton=gauss_newton),
        "boxes": costs.BoxObstacleCost([[0.45, 0.45, 0.38]], [[0.6, 0.55, 0.47]], weight=40.0, margin=0.02,
                                       gauss_newton=gauss_newton),
        "speed": costs.SpeedLimitCost(1.0, weight=10.0, gauss_newton=gauss_newton),
    }


def _fd_grad(f, Z: np.ndarray, h: float = 1e-6) -> np.ndarray:
    g = np.zeros_like(Z)
    for idx in np.ndindex(Z.shape):
        Zp, Zm = Z.copy(), Z.copy()
        Zp[idx] += h
        Zm[idx] -= h
        g[idx] = (f(Zp) - f(Zm)) / (2 * h)
    return g


@pytest.mark.parametrize("name", ["quadratic", "table", "workspace", "spheres", "boxes", "speed"])
def test_derivatives_match_finite_differences(name: str, rng: np.random.Generator) -> None:
    term = _terms(gauss_newton=False)[name]
    X, U = _trajectory(rng)
    d = term.derivatives(X, U)
    assert term.value(X, U) > 0.0  # the penalty is active: the check is not vacuous
    gx = _fd_grad(lambda Z: term.value(Z, U), X)
    gu = _fd_grad(lambda Z: term.value(X, Z), U)
    np.testing.assert_allclose(d.l_x, gx, atol=1e-6, rtol=1e-6)
    np.testing.assert_allclose(d.l_u, gu, atol=1e-6, rtol=1e-6)
    # Hessians: finite differences of the analytic gradients, per time step (the cost is stage-separable)
    h = 1e-6
    for t in range(T + 1):
        H = np.zeros((NX, NX))
        for i in range(NX):
            Xp, Xm = X.copy(), X.copy()
            Xp[t, i] += h
            Xm[t, i] -= h
            H[:, i] = (term.gradients(Xp, U)[0][t] - term.gradients(Xm, U)[0][t]) / (2 * h)
        np.testing.assert_allclose(d.l_xx[t], H, atol=1e-4, rtol=1e-5)
    for t in range(T):
        Huu, Hux = np.zeros((NU, NU)), np.zeros((NU, NX))
        for i in range(NU):
            Up, Um = U.copy(), U.copy()
            Up[t, i] += h
            Um[t, i] -= h
            Huu[:, i] = (term.gradients(X, Up)[1][t] - term.gradients(X, Um)[1][t]) / (2 * h)
        for i in range(NX):
            Xp, Xm = X.copy(), X.copy()
            Xp[t, i] += h
            Xm[t, i] -= h
            Hux[:, i] = (term.gradients(Xp, U)[1][t] - term.gradients(Xm, U)[1][t]) / (2 * h)
        np.testing.assert_allclose(d.l_uu[t], Huu, atol=1e-4)
        np.testing.assert_allclose(d.l_ux[t], Hux, atol=1e-4)


@pytest.mark.parametrize("name", ["spheres", "boxes", "speed"])
def test_gauss_newton_hessian_is_psd_and_gradient_exact(name: str, rng: np.random.Generator) -> None:
    exact, gn = _terms(False)[name], _terms(True)[name]
    X, U = _trajectory(rng)
    np.testing.assert_allclose(gn.derivatives(X, U).l_x, exact.derivatives(X, U).l_x, atol=1e-12)
    eig = np.linalg.eigvalsh(gn.derivatives(X, U).l_xx)
    assert eig.min() > -1e-9


def test_sum_and_batched_values(rng: np.random.Generator) -> None:
    terms = list(_terms(True).values())
    total = costs.SumCost(terms)
    X, U = _trajectory(rng)
    assert total.value(X, U) == pytest.approx(sum(t.value(X, U) for t in terms), rel=1e-12)
    chained = terms[0] + terms[1] + terms[2]
    assert len(chained.terms) == 3
    Xb = np.stack([X, X + 0.01, X - 0.02])
    Ub = np.stack([U, 2 * U, -U])
    batched = total.value(Xb, Ub)
    assert batched.shape == (3,)
    for i in range(3):
        assert batched[i] == pytest.approx(total.value(Xb[i], Ub[i]), rel=1e-12)


def test_quadratic_cost_closed_form() -> None:
    Q, R, Qf = 2.0 * np.eye(2), 3.0 * np.eye(1), 5.0 * np.eye(2)
    c = costs.QuadraticCost(Q, R, Qf, x_ref=np.array([1.0, 0.0]))
    X = np.array([[1.0, 1.0], [2.0, 0.0], [0.0, 0.0]])
    U = np.array([[1.0], [2.0]])
    # ½(2·1 + 2·1) + ½(3·1 + 3·4) + ½·5·1
    assert c.value(X, U) == pytest.approx(2.0 + 7.5 + 2.5)


def test_violation_ignores_margin() -> None:
    s = costs.SphereObstacleCost([[0.0, 0.0, 0.0]], [0.1], margin=0.05)
    assert s.violation(np.array([[0.12, 0.0, 0.0]]))[0, 0] == 0.0  # inside the margin, outside the sphere
    assert s.violation(np.array([[0.07, 0.0, 0.0]]))[0, 0] == pytest.approx(0.03)
    assert s.value(np.array([[0.12, 0.0, 0.0]]), np.zeros((0, 3))) > 0.0  # but the margin is penalised


def test_bad_cost_input() -> None:
    with pytest.raises(TrajectoryError, match="QuadraticCost Q"):
        costs.QuadraticCost(np.eye(3), np.eye(1), np.eye(2))
    with pytest.raises(TrajectoryError, match="x_ref"):
        costs.QuadraticCost(np.eye(2), np.eye(1), np.eye(2), x_ref=np.zeros(3))
    with pytest.raises(TrajectoryError, match="NaN"):
        costs.QuadraticCost(np.eye(2) * np.nan, np.eye(1), np.eye(2))
    with pytest.raises(TrajectoryError, match="radii"):
        costs.SphereObstacleCost([[0, 0, 0]], [-1.0])
    with pytest.raises(TrajectoryError, match="lo < hi"):
        costs.BoxObstacleCost([[0, 0, 0]], [[1, -1, 1]])
    with pytest.raises(TrajectoryError, match="weight"):
        costs.table_cost(0.4, weight=0.0)
    with pytest.raises(TrajectoryError):
        costs.QuadraticCost(np.eye(2), np.eye(1), np.eye(2)).value(np.zeros((3, 2)), np.zeros((3, 1)))
