"""Iterative LQR (Li & Todorov 2004) with the regularisation and line search of Tassa, Erez & Todorov (2012).

One iteration:

1. derivatives of the dynamics (:meth:`Dynamics.jacobians`) and of the cost (:meth:`Cost.derivatives`) along
   the nominal trajectory, **vectorised over the horizon**;
2. the backward Riccati sweep, the only sequential part. It works on augmented matrices
   z = [δx, 1, δu] so that one step is: Q_t = L_t + F_tᵀ V_{t+1} F_t (two small products into a preallocated
   buffer), one LAPACK Cholesky solve (``dposv``, whose status is also the positive-definiteness test) for
   the gains, and one value update; the per-step views are built once per solver, so the loop does no
   indexing. With μ = 0 and no control box the value
   update is the Schur complement V = Q_{x1,x1} − Q_{x1,u} Q_uu⁻¹ Q_{u,x1}; with μ > 0 it is Tassa's
   V = Q_xx + KᵀQ_uu K + KᵀQ_ux + Q_uxᵀK with the unregularised Q and gains from Q_uu + μ f_uᵀf_u,
   Q_ux + μ f_uᵀf_x (regularisation of V_xx, Tassa 2012 eq. 10);
3. a backtracking line search over α ∈ 10^linspace(0, −3, 11), **all step sizes rolled out at once** (one
   batched rollout), accepting the largest α whose actual / expected reduction exceeds
   ``accept_ratio`` (Tassa: > 0).

Regularisation schedule (Tassa 2012): μ starts at ``mu_init`` (1), grows by Δ ← max(Δ·1.6, 1.6), μ ← max(μΔ,
μ_min) after a failed backward or forward pass, shrinks by Δ ← min(Δ/1.6, 1/1.6), μ ← μΔ (set to 0 below
μ_min = 1e-6) after an accepted step; beyond μ_max = 1e10 the solver gives up with ``converged=False``.

Control limits: a per-step box-QP (projected Newton, Tassa, Mansard & Todorov 2014) for the feed-forward k_t;
the feedback rows of clamped controls are zero; rollouts clip u to the box.

Convergence: the scaled feed-forward norm mean_t max_i |k_t,i| / (|u_t,i| + 1) < ``tol_grad`` while μ < 1e-5
(Tassa's criterion), or an accepted relative cost reduction below ``tol_cost``.

On a linear-quadratic problem with ``mu_init=0`` the first backward pass is the exact discrete-time LQR,
the step α = 1 is accepted, and the next backward pass finds k ≈ 0: converged after one iteration. With the
default μ = 1 the same problem takes a few iterations while μ decays to 0.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
from scipy.linalg.lapack import dposv as _dposv
from scipy.linalg.lapack import dpotrf as _dpotrf

from rtg.errors import ConfigError, TrajectoryError
from rtg.trajectory.costs import Cost
from rtg.trajectory.dynamics import Dynamics

__all__ = ["ILQRConfig", "ILQRResult", "ILQR", "box_qp"]

_DEFAULT_ALPHAS = tuple(float(a) for a in 10.0 ** np.linspace(0.0, -3.0, 11))


@dataclass(frozen=True)
class ILQRConfig:
    """Settings of :class:`ILQR`.

    Attributes:
        max_iterations: accepted-or-rejected iterations at most (≥ 1).
        tol_grad: Tassa's scaled feed-forward norm below which the solution is converged.
        tol_cost: relative cost reduction of an accepted step below which it is converged.
        mu_init, mu_min, mu_max, mu_factor: regularisation schedule (Tassa 2012: 1, 1e-6, 1e10, 1.6).
        alphas: line-search step sizes, decreasing, in (0, 1].
        accept_ratio: accept a step when actual / expected reduction > this (Tassa: 0).
        u_min, u_max: control box per control dimension, or None for unconstrained controls.
        box_qp_iterations: projected-Newton iterations per step when a box is set.
    """

    max_iterations: int = 100
    tol_grad: float = 1e-7
    tol_cost: float = 1e-10
    mu_init: float = 1.0
    mu_min: float = 1e-6
    mu_max: float = 1e10
    mu_factor: float = 1.6
    alphas: tuple[float, ...] = _DEFAULT_ALPHAS
    accept_ratio: float = 0.0
    u_min: tuple[float, ...] | None = None
    u_max: tuple[float, ...] | None = None
    box_qp_iterations: int = 30

    def __post_init__(self) -> None:
        def bad(name: str, expected: str) -> ConfigError:
            return ConfigError(f"ILQRConfig.{name}: expected {expected}, found {getattr(self, name)!r}")

        if not isinstance(self.max_iterations, int) or self.max_iterations < 1:
            raise bad("max_iterations", "an int ≥ 1")
        for name in ("tol_grad", "tol_cost"):
            if not (getattr(self, name) >= 0):
                raise bad(name, "a value ≥ 0")
        if not (0 <= self.mu_init <= self.mu_max):
            raise bad("mu_init", "0 ≤ mu_init ≤ mu_max")
        if not (0 < self.mu_min < self.mu_max):
            raise bad("mu_min", "0 < mu_min < mu_max")
        if not (self.mu_factor > 1):
            raise bad("mu_factor", "a value > 1")
        a = np.asarray(self.alphas, dtype=float)
        if a.ndim != 1 or a.size == 0 or np.any(~((a > 0) & (a <= 1))) or np.any(np.diff(a) >= 0):
            raise bad("alphas", "a non-empty strictly decreasing sequence in (0, 1]")
        if (self.u_min is None) != (self.u_max is None):
            raise bad("u_min", "u_min and u_max both set or both None")
        if self.u_min is not None:
            lo, hi = np.asarray(self.u_min, float), np.asarray(self.u_max, float)
            if lo.shape != hi.shape or lo.ndim != 1 or np.any(~(lo < hi)):
                raise bad("u_max", "u_min < u_max element-wise, same length")
        if not isinstance(self.box_qp_iterations, int) or self.box_qp_iterations < 1:
            raise bad("box_qp_iterations", "an int ≥ 1")


@dataclass
class ILQRResult:
    """Solution of :meth:`ILQR.solve` and the linear-Gaussian policy around it.

    Policy (slides, Levine & Abbeel 2014): p(u_t | x_t) = N(K_t (x_t − x̄_t) + k_t + ū_t, Σ_t), Σ_t = Q_uu,t⁻¹.

    Attributes:
        X: (T+1, nx) nominal states x̄.
        U: (T, nu) nominal controls ū.
        K: (T, nu, nx) feedback gains at the returned nominal.
        k: (T, nu) feed-forward steps at the returned nominal (≈ 0 when converged).
        Sigma: (T, nu, nu) Q_uu⁻¹ (of the regularised Q_uu when μ > 0 was needed).
        cost: J(X, U).
        cost_history: costs of the initial and every accepted trajectory, in order.
        converged: whether a convergence criterion was met.
        iterations: accepted steps.
        reason: why the solver stopped, in words.
        mu: final regularisation.
        n_backward: backward passes run.
        solve_time: wall-clock seconds (informative only).
    """

    X: np.ndarray
    U: np.ndarray
    K: np.ndarray
    k: np.ndarray
    Sigma: np.ndarray
    cost: float
    cost_history: list[float]
    converged: bool
    iterations: int
    reason: str
    mu: float = 0.0
    n_backward: int = 0
    solve_time: float = field(default=0.0, compare=False)

    def control(self, x: np.ndarray, t: int) -> np.ndarray:
        """Mean of the policy: u = K_t (x − x̄_t) + k_t + ū_t, x (nx,) → (nu,)."""
        return self.U[t] + self.k[t] + self.K[t] @ (np.asarray(x, dtype=float) - self.X[t])


def box_qp(
    H: np.ndarray, g: np.ndarray, lower: np.ndarray, upper: np.ndarray, x0: np.ndarray, max_iter: int = 30
) -> tuple[np.ndarray, np.ndarray]:
    """Minimise ½ xᵀHx + gᵀx subject to lower ≤ x ≤ upper by projected Newton (Tassa et al. 2014).

    Args:
        H: (n, n) positive-definite Hessian.
        g: (n,) gradient at 0.
        lower, upper: (n,) box.
        x0: (n,) warm start.
        max_iter: Newton iterations at most.

    Returns:
        x (n,) the minimiser and free (n,) bool, the dimensions not clamped at the solution.
    """
    x = np.clip(x0, lower, upper)
    free = np.ones(x.shape, dtype=bool)
    val = 0.5 * x @ H @ x + g @ x
    for _ in range(max_iter):
        grad = g + H @ x
        clamped = ((x <= lower) & (grad > 0)) | ((x >= upper) & (grad < 0))
        free = ~clamped
        if not free.any() or np.max(np.abs(grad[free])) < 1e-12:
            break
        dx = np.zeros_like(x)
        dx[free] = -np.linalg.solve(H[np.ix_(free, free)], grad[free])
        step, accepted = 1.0, False
        while step > 1e-10:
            xn = np.clip(x + step * dx, lower, upper)
            vn = 0.5 * xn @ H @ xn + g @ xn
            if vn - val <= 0.1 * grad @ (xn - x):  # Armijo on the projected step
                accepted = True
                break
            step *= 0.6
        if not accepted:
            break
        improvement = val - vn
        x, val = xn, vn
        if improvement < 1e-14 * (1.0 + abs(val)):
            break
    grad = g + H @ x
    free = ~(((x <= lower) & (grad > 0)) | ((x >= upper) & (grad < 0)))
    return x, free


class ILQR:
    """iLQR trajectory optimiser over a fixed horizon.

    Args:
        dynamics: discrete-time model (``nx``, ``nu``).
        cost: trajectory cost J(X, U).
        horizon: T ≥ 1 control steps.
        config: solver settings.

    Raises:
        TrajectoryError: horizon ≤ 0, a time-varying model shorter than the horizon, or a control box of the
            wrong length.
    """

    def __init__(self, dynamics: Dynamics, cost: Cost, horizon: int, config: ILQRConfig | None = None) -> None:
        if not isinstance(horizon, (int, np.integer)) or horizon <= 0:
            raise TrajectoryError(f"ILQR horizon: expected an int ≥ 1, found {horizon!r}")
        if dynamics.horizon_max is not None and horizon > dynamics.horizon_max:
            raise TrajectoryError(
                f"ILQR horizon: {horizon} exceeds the time-varying model's length {dynamics.horizon_max}"
            )
        self.dynamics = dynamics
        self.cost = cost
        self.horizon = int(horizon)
        self.config = config or ILQRConfig()
        nx, nu = dynamics.nx, dynamics.nu
        if self.config.u_min is not None:
            self.u_min = np.asarray(self.config.u_min, dtype=float)
            self.u_max = np.asarray(self.config.u_max, dtype=float)
            if self.u_min.shape != (nu,):
                raise TrajectoryError(f"ILQRConfig.u_min: expected {nu} values (nu), found {self.u_min.shape[0]}")
        else:
            self.u_min = self.u_max = None
        T, n1, nz = self.horizon, nx + 1, nx + 1 + nu
        # Preallocated work arrays of the Riccati sweep. P_t = [F_tᵀ | L_t] (nz, n1+nz) and the stacked
        # right factor R = [[V F_t], [I]] (n1+nz, nz) give Q_t = L_t + F_tᵀ V F_t = P_t R in one product.
        self._P = np.zeros((T, nz, n1 + nz))
        self._Ft = self._P[:, :, :n1]
        self._L = self._P[:, :, n1:]
        self._F = np.zeros((T, n1, nz))
        self._F[:, nx, nx] = 1.0
        self._Q = np.empty((T, nz, nz))
        self._G = np.empty((T, nu, n1))
        self._E = np.zeros((T, nu, nz))  # μ-regularisation direction: [f_uᵀf_x, 0, f_uᵀf_u]
        self._VT = np.zeros((n1, n1))
        self._R = np.zeros((n1 + nz, nz))
        self._R[n1:] = np.eye(nz)
        self._RV = self._R[:n1]  # contiguous rows: the product V F is written here
        self._Emu = np.zeros((T, nu, nz))
        self._Gs: list[np.ndarray] = [self._G[0]] * T  # per-step gains of the lean sweep, in time order
        P, F, Q = self._P, self._F, self._Q
        # Per-step views into the work arrays, built once: the loop does no indexing or slicing.
        self._steps = [
            (
                P[t],
                F[t],
                Q[t],
                Q[t, n1:, n1:],
                Q[t, n1:, :n1],
                Q[t, :n1, n1:],
                Q[t, :n1, :n1],
                self._G[t],
                self._Emu[t, :, n1:],
                self._Emu[t, :, :n1],
            )
            for t in range(T - 1, -1, -1)
        ]

    # ------------------------------------------------------------------ helpers
    def _validate(self, x0: np.ndarray, U0: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
        nx, nu, T = self.dynamics.nx, self.dynamics.nu, self.horizon
        x0 = np.asarray(x0, dtype=np.float64)
        if x0.shape != (nx,):
            raise TrajectoryError(f"ILQR.solve x0: expected shape ({nx},), found {x0.shape}")
        if not np.all(np.isfinite(x0)):
            raise TrajectoryError("ILQR.solve x0: expected finite values, found NaN or Inf")
        U = np.zeros((T, nu)) if U0 is None else np.array(U0, dtype=np.float64)
        if U.shape != (T, nu):
            raise TrajectoryError(f"ILQR.solve U0: expected shape ({T}, {nu}), found {U.shape}")
        if not np.all(np.isfinite(U)):
            raise TrajectoryError("ILQR.solve U0: expected finite values, found NaN or Inf")
        if self.u_min is not None:
            np.clip(U, self.u_min, self.u_max, out=U)
        return x0, U

    def _linearise(self, X: np.ndarray, U: np.ndarray) -> None:
        nx, nu = self.dynamics.nx, self.dynamics.nu
        fx, fu = self.dynamics.jacobians(X, U)
        d = self.cost.derivatives(X, U)
        L, F, E = self._L, self._F, self._E
        ix, iu = slice(0, nx), slice(nx + 1, nx + 1 + nu)
        L[:, ix, ix] = d.l_xx[:-1]
        L[:, ix, nx] = d.l_x[:-1]
        L[:, nx, ix] = d.l_x[:-1]
        L[:, iu, iu] = d.l_uu
        L[:, iu, nx] = d.l_u
        L[:, nx, iu] = d.l_u
        L[:, iu, ix] = d.l_ux
        L[:, ix, iu] = np.swapaxes(d.l_ux, 1, 2)
        F[:, ix, ix] = fx
        F[:, ix, iu] = fu
        fuT = np.swapaxes(fu, 1, 2)
        E[:, :, ix] = fuT @ fx
        E[:, :, iu] = fuT @ fu
        self._VT[ix, ix] = d.l_xx[-1]
        self._VT[ix, nx] = d.l_x[-1]
        self._VT[nx, ix] = d.l_x[-1]
        self._Ft[...] = np.swapaxes(F, 1, 2)

    def _backward(self, mu: float, U: np.ndarray, k_prev: np.ndarray | None) -> bool:
        """Riccati sweep at the current linearisation; fills self._G (gains) and self._Q. False on failure.

        Q_uu (regularised) is factorised by LAPACK ``dposv`` (Cholesky solve), whose status doubles as the
        positive-definiteness test: the sweep stops at the first step where it fails.
        """
        G, E, R, RV, T = self._G, self._E, self._R, self._RV, self.horizon
        V = self._VT
        if mu == 0.0 and self.u_min is None:
            # The lean sweep (about 3 µs per step for nx = 6, nu = 3): two BLAS products into preallocated
            # buffers, one LAPACK call, one product and one difference; nothing else touches memory.
            posv, Gs, i = _dposv, self._Gs, T
            for Pt, Ft, Qt, Quu, Qux1, Qx1u, Q11, _, _, _ in self._steps:
                V.dot(Ft, out=RV)
                Pt.dot(R, out=Qt)
                _, Gt, info = posv(Quu, Qux1)
                if info != 0:
                    return False
                i -= 1
                Gs[i] = Gt
                V = Q11 - Qx1u.dot(Gt)
            G[...] = Gs
        else:
            np.multiply(E, mu, out=self._Emu)  # μ f_uᵀ[f_x, 0, f_u] for the whole horizon at once
            box = self.u_min is not None
            for t, (Pt, Ft, Qt, Quu, Qux1, Qx1u, Q11, Gt_out, Emu_u, Emu_x) in zip(
                range(T - 1, -1, -1), self._steps
            ):
                V.dot(Ft, out=RV)
                Pt.dot(R, out=Qt)
                Quu_r = Quu + Emu_u
                Qux1_r = Qux1 + Emu_x
                if not box:
                    _, Gt, info = _dposv(Quu_r, Qux1_r)
                    if info != 0:
                        return False
                else:
                    if _dpotrf(Quu_r)[1] != 0:
                        return False
                    try:
                        Gt = self._box_gains(Quu_r, Qux1_r, U[t], None if k_prev is None else k_prev[t])
                    except np.linalg.LinAlgError:
                        return False
                Gt_out[...] = Gt
                # Tassa's update with the unregularised Q and the gains K = −G:
                # V = Q11 + GᵀQuuG − GᵀQ_u,x1 − Q_x1,u G
                QxG = Qx1u.dot(Gt)
                V = Q11 + Gt.T.dot(Quu.dot(Gt)) - QxG - QxG.T
            if not np.all(np.isfinite(V)):
                return False
        return bool(np.all(np.isfinite(G)) and np.all(np.isfinite(V)))

    def _box_gains(self, Quu: np.ndarray, Qux1: np.ndarray, u: np.ndarray, k0: np.ndarray | None) -> np.ndarray:
        nx = Qux1.shape[1] - 1
        kt, free = box_qp(
            Quu,
            Qux1[:, nx],
            self.u_min - u,
            self.u_max - u,
            np.zeros_like(u) if k0 is None else k0,
            self.config.box_qp_iterations,
        )
        Gt = np.zeros_like(Qux1)
        Gt[:, nx] = -kt
        if free.any():
            Gt[np.ix_(free, np.arange(nx))] = np.linalg.solve(Quu[np.ix_(free, free)], Qux1[free, :nx])
        return Gt

    def _gains(self) -> tuple[np.ndarray, np.ndarray]:
        nx = self.dynamics.nx
        return -self._G[:, :, :nx].copy(), -self._G[:, :, nx].copy()

    # ------------------------------------------------------------------ solve
    def solve(self, x0: np.ndarray, U0: np.ndarray | None = None) -> ILQRResult:
        """Optimise the controls from x0, starting from U0 (warm start; zeros when None).

        Args:
            x0: (nx,) initial state.
            U0: (T, nu) initial controls (clipped to the box), e.g. a previous solution's U.

        Returns:
            :class:`ILQRResult`. ``converged=False`` with a ``reason`` when the cost cannot be reduced further
            (regularisation beyond μ_max) or the iteration budget ran out; its arrays are always finite.

        Raises:
            TrajectoryError: bad x0 / U0 shape or values, or the initial rollout is not finite.
        """
        t_start = time.perf_counter()
        cfg = self.config
        x0, U = self._validate(x0, U0)
        with np.errstate(over="ignore", invalid="ignore"):  # non-finite rollouts are reported below
            X = self.dynamics.rollout(x0, U)
            J = float(self.cost.value(X, U))
        if not (np.all(np.isfinite(X)) and np.isfinite(J)):
            raise TrajectoryError("ILQR.solve: the initial rollout from x0 with U0 is not finite (unstable model?)")
        nx, nu = self.dynamics.nx, self.dynamics.nu
        alphas = np.asarray(cfg.alphas, dtype=float)
        mu, dmu, f = float(cfg.mu_init), 1.0, cfg.mu_factor
        history = [J]
        converged, reason = False, f"iteration budget of {cfg.max_iterations} exhausted"
        iterations = n_backward = 0
        fresh = False  # whether self._G holds gains computed at the current nominal (X, U)
        k_prev: np.ndarray | None = None
        need_linearise = True

        def increase(mu: float, dmu: float) -> tuple[float, float]:
            dmu = max(dmu * f, f)
            return max(mu * dmu, cfg.mu_min), dmu

        for _ in range(cfg.max_iterations):
            if need_linearise:
                self._linearise(X, U)
                need_linearise = False
            ok = self._backward(mu, U, k_prev)
            n_backward += 1
            if not ok:
                mu, dmu = increase(mu, dmu)
                fresh = False
                if mu > cfg.mu_max:
                    reason = f"backward pass failed (Q_uu not positive definite) with μ beyond mu_max={cfg.mu_max:g}"
                    break
                continue
            fresh = True
            K, k = self._gains()
            k_prev = k
            gnorm = float(np.mean(np.max(np.abs(k) / (np.abs(U) + 1.0), axis=1)))
            if gnorm < cfg.tol_grad and mu < 1e-5:
                converged, reason = True, f"feed-forward norm {gnorm:.2e} < tol_grad={cfg.tol_grad:g}"
                break
            Qu = self._Q[:, nx + 1 :, nx]
            Quu = self._Q[:, nx + 1 :, nx + 1 :]
            dV1 = float(np.sum(k * Qu))
            dV2 = float(0.5 * np.einsum("ti,tij,tj->", k, Quu, k))
            with np.errstate(over="ignore", invalid="ignore"):  # diverging step sizes are rejected below
                Xs, Us = self.dynamics.rollout_policy(x0, X, U, K, k, alphas, self.u_min, self.u_max)
                Js = np.asarray(self.cost.value(Xs, Us), dtype=float).reshape(-1)
            finite = np.isfinite(Js) & np.all(np.isfinite(Xs), axis=(1, 2))
            accepted = -1
            for i, a in enumerate(alphas):
                if not finite[i]:
                    continue
                expected = -(a * dV1 + a * a * dV2)
                dJ = J - Js[i]
                z = dJ / expected if expected > 0 else np.sign(dJ)
                if z > cfg.accept_ratio:
                    accepted = i
                    break
            if accepted < 0:
                mu, dmu = increase(mu, dmu)
                if mu > cfg.mu_max:
                    reason = f"line search found no cost reduction with μ beyond mu_max={cfg.mu_max:g}"
                    break
                continue
            dJ = J - float(Js[accepted])
            X, U, J = Xs[accepted].copy(), Us[accepted].copy(), float(Js[accepted])
            history.append(J)
            iterations += 1
            fresh = False
            need_linearise = True
            dmu = min(dmu / f, 1.0 / f)
            mu = mu * dmu if mu * dmu > cfg.mu_min else 0.0
            if dJ < cfg.tol_cost * max(abs(J), 1e-12):
                converged, reason = True, f"relative cost reduction {dJ / max(abs(J), 1e-12):.2e} < tol_cost"
                break

        if not fresh or mu > 0:
            # The returned policy is the unregularised one at the returned nominal where Q_uu allows it
            # (μ = 0 first, then growing μ): one more backward pass there.
            if need_linearise:
                self._linearise(X, U)
            mu_final = 0.0
            fresh = False
            for _ in range(80):
                ok = self._backward(mu_final, U, k_prev)
                n_backward += 1
                if ok:
                    fresh, mu = True, mu_final
                    break
                mu_final = max(mu_final * f * f, cfg.mu_min)
                if mu_final > cfg.mu_max:
                    break
        if fresh:
            K, k = self._gains()
            Quu_r = self._Q[:, nx + 1 :, nx + 1 :] + mu * self._E[:, :, nx + 1 :]
            Sigma = np.linalg.inv(Quu_r)
        else:  # no positive-definite model at the nominal: open-loop result, no feedback
            K, k = np.zeros((self.horizon, nu, nx)), np.zeros((self.horizon, nu))
            Sigma = np.zeros((self.horizon, nu, nu))
            converged = False
            reason += "; no positive-definite backward pass at the final nominal (zero gains returned)"
        return ILQRResult(
            X=X,
            U=U,
            K=K,
            k=k,
            Sigma=Sigma,
            cost=J,
            cost_history=history,
            converged=converged,
            iterations=iterations,
            reason=reason,
            mu=mu,
            n_backward=n_backward,
            solve_time=time.perf_counter() - t_start,
        )
