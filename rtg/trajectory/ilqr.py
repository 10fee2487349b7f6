"""Iterative LQR (Li & Todorov 2004) with the regularisation and line search of Tassa, Erez & Todorov (2012).

One iteration:

1. derivatives of the dynamics (:meth:`Dynamics.jacobians`) and of the cost (:meth:`Cost.derivatives`) along
   the nominal trajectory, **vectorised over the horizon**;
2. the backward Riccati sweep, the only sequential part. It works on augmented matrices
   z = [δx, 1, δu] so that one step is: Q_t = L_t + F_tᵀ V_{t+1} F_t (one small product of preallocated
   stacked buffers), one LAPACK Cholesky solve (``dposv``, whose status is also the positive-definiteness
   test) for the gains, and the value update carried as the product V_t F_{t-1} (V itself is never formed);
   the per-step views are built once per solver, so the loop does no indexing. With μ = 0 and no control
   box the value update is the Schur complement V = Q_{x1,x1} − Q_{x1,u} Q_uu⁻¹ Q_{u,x1}; with μ > 0 it is Tassa's
   V = Q_xx + KᵀQ_uu K + KᵀQ_ux + Q_uxᵀK with the unregularised Q and gains from Q_uu + μ f_uᵀf_u,
   Q_ux + μ f_uᵀf_x (regularisation of V_xx, Tassa 2012 eq. 10);
3. a backtracking line search over α ∈ 10^linspace(0, −3, 11), **all step sizes rolled out at once** (one
   batched rollout), accepting the largest α whose actual / expected reduction exceeds
   ``accept_ratio`` (Tassa: > 0).

Regularisation schedule (Tassa 2012): μ starts at ``mu_init``, grows by Δ ← max(Δ·1.6, 1.6), μ ← max(μΔ,
μ_min) after a failed backward or forward pass, shrinks by Δ ← min(Δ/1.6, 1/1.6), μ ← μΔ (set to 0 below
μ_min = 1e-6) after an accepted step; beyond μ_max = 1e10 the solver gives up with ``converged=False``.
Default start: ``mu_init = 0``, the floor of the schedule — the Crocoddyl choice (``SolverDDP`` starts at its
``reg_min`` = 1e-9 and raises the regularisation only on failure; crocoddyl 3.2.1: reg_incFactor =
reg_decFactor = 10, reg_max = 1e9). Tassa's paper starts at μ = 1 (``ILQRConfig(mu_init=1.0)``), which is
more cautious on the first step of a non-convex problem but costs a few iterations while μ decays; the
line search and the growth on failure keep the μ = 0 start safe (cost never increases).

Control limits: a per-step box-QP (projected Newton, Tassa, Mansard & Todorov 2014) for the feed-forward k_t;
the feedback rows of clamped controls are zero; rollouts clip u to the box.

Convergence: the scaled feed-forward norm mean_t max_i |k_t,i| / (|u_t,i| + 1) < ``tol_grad`` while μ < 1e-5
(Tassa's criterion), or an accepted relative cost reduction below ``tol_cost``.

On a linear-quadratic problem with the default ``mu_init=0`` the first backward pass is the exact
discrete-time LQR, the step α = 1 is accepted, and the next backward pass finds k ≈ 0: converged after one
iteration (two backward passes, as Crocoddyl's DDP). With Tassa's μ = 1 start the same problem takes a few
iterations while μ decays to 0.

The backward sweep works on views, forms ``Ftᵀ V F`` once, solves with ``dposv`` and keeps V explicit; its
speed against Crocoddyl is in BENCHMARKS.md ("Reaching").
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
        mu_init: first regularisation μ. Default 0: start at the floor of the schedule and grow only after
            a failed backward pass or a rejected step, as Crocoddyl's ``SolverDDP`` does (it starts at
            ``reg_min`` = 1e-9, ×10 on failure, ÷10 on success, up to ``reg_max`` = 1e9; crocoddyl 3.2.1
            defaults). Tassa 2012 starts at μ = 1: ``ILQRConfig(mu_init=1.0)`` gives that schedule, which
            spends a few extra iterations on easy (e.g. linear-quadratic) problems while μ decays.
        mu_min, mu_max, mu_factor: rest of the schedule (Tassa 2012: 1e-6, 1e10, 1.6); μ below mu_min is 0.
        alphas: line-search step sizes, decreasing, in (0, 1].
        accept_ratio: accept a step when actual / expected reduction > this (Tassa: 0).
        u_min, u_max: control box per control dimension, or None for unconstrained controls.
        box_qp_iterations: projected-Newton iterations per step when a box is set.
    """

    max_iterations: int = 100
    tol_grad: float = 1e-7
    tol_cost: float = 1e-10
    mu_init: float = 0.0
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
        # Preallocated work arrays of the Riccati sweep (see _backward):
        #   P_t = [F_tᵀ | L_t] (nz, n1+nz) and R = [[V_{t+1} F_t], [I]] (n1+nz, nz): Q_t = P_t R;
        #   S_t = [[F_{t-1}], [−G_t F_{t-1}]] (nz, nz) and NF_t = −F_{t-1}: V_t F_{t-1} = Q_t[:n1] S_t.
        self._P = np.zeros((T, nz, n1 + nz))
        self._Ft = self._P[:, :, :n1]
        self._L = self._P[:, :, n1:]
        self._F = np.zeros((T, n1, nz))
        self._F[:, nx, nx] = 1.0
        self._S = np.zeros((T, nz, nz))
        self._NF = np.zeros((T, n1, nz))
        self._Q = np.empty((T, nz, nz))
        self._G = np.empty((T, nu, n1))
        self._Gs: list[np.ndarray] = [self._G[0]] * T  # per-step gains of a sweep, in time order
        self._E = np.zeros((T, nu, nz))  # μ-regularisation direction: [f_uᵀf_x, 0, f_uᵀf_u]
        self._E_stale = True
        self._fxu: tuple[np.ndarray, np.ndarray] | None = None
        self._Emu = np.zeros((T, nu, nz))
        self._VT = np.zeros((n1, n1))
        self._R = np.zeros((n1 + nz, nz))
        self._R[n1:] = np.eye(nz)
        self._RV = self._R[:n1]  # contiguous rows: V F is written here
        self._Z = np.empty((nz, nz))
        P, Q, S, NF, Emu = self._P, self._Q, self._S, self._NF, self._Emu
        # Per-step views into the work arrays, built once, in sweep order (t = T−1 … 0): the loop does no
        # indexing or slicing. Blocks of Q_t: [x1, u] × [x1, u] with x1 = (δx, 1).
        self._steps = [
            (P[t], Q[t], Q[t, n1:, n1:], Q[t, n1:, :n1], Q[t, :n1], S[t], S[t, n1:], NF[t], Emu[t, :, n1:],
             Emu[t, :, :n1])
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
        L, F = self._L, self._F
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
        self._fxu = (fx, fu)  # the regularisation direction E is formed only when μ > 0 is needed
        self._E_stale = True
        self._VT[ix, ix] = d.l_xx[-1]
        self._VT[ix, nx] = d.l_x[-1]
        self._VT[nx, ix] = d.l_x[-1]
        self._Ft[...] = np.swapaxes(F, 1, 2)
        self._S[1:, : nx + 1] = F[:-1]
        np.negative(F[:-1], out=self._NF[1:])

    def _backward(self, mu: float, U: np.ndarray, k_prev: np.ndarray | None) -> bool:
        """Riccati sweep at the current linearisation; fills self._G (gains) and self._Q. False on failure.

        The value matrix V is never formed: only V_{t+1} F_t enters the next step. With μ = 0 and no box,
        V_t F_{t-1} = Q_x1,x1 F − Q_x1,u G F = Q_t[:n1] S_t with S_t = [[F_{t-1}], [−G_t F_{t-1}]], so one step
        is four calls: Q_t = P_t R, the Cholesky solve Q_uu G = Q_u,x1 (LAPACK ``dposv``, whose status is the
        positive-definiteness test), −G F = G·(−F) and Q_t[:n1] S_t, into preallocated buffers. With μ > 0 (or
        a box) Tassa's update V = Q11 + GᵀQ_uu G − GᵀQ_u,x1 − Q_x1,u G with the unregularised Q gives
        V F = Z_x1 − Gᵀ Z_u, Z = Q_t S_t.
        """
        T, R, RV, Z, Gs = self.horizon, self._R, self._RV, self._Z, self._Gs
        n1 = self.dynamics.nx + 1
        Zx, Zu = Z[:n1], Z[n1:]
        self._VT.dot(self._F[T - 1], out=RV)
        posv, i = _dposv, T
        if mu == 0.0 and self.u_min is None:
            for Pt, Qt, Quu, Qux1, Qrows, St, Sb, NFt, _, _ in self._steps:
                Pt.dot(R, out=Qt)
                _, Gt, info = posv(Quu, Qux1)
                if info != 0:
                    return False
                i -= 1
                Gs[i] = Gt
                Gt.dot(NFt, out=Sb)
                Qrows.dot(St, out=RV)
        else:
            if self._E_stale:
                fx, fu = self._fxu
                fuT = np.swapaxes(fu, 1, 2)
                self._E[:, :, : n1 - 1] = fuT @ fx
                self._E[:, :, n1:] = fuT @ fu
                self._E_stale = False
            np.multiply(self._E, mu, out=self._Emu)  # μ f_uᵀ[f_x, 0, f_u] for the whole horizon at once
            box = self.u_min is not None
            for Pt, Qt, Quu, Qux1, _, St, Sb, NFt, Emu_u, Emu_x in self._steps:
                i -= 1
                Pt.dot(R, out=Qt)
                Quu_r = Quu + Emu_u
                Qux1_r = Qux1 + Emu_x
                if not box:
                    _, Gt, info = posv(Quu_r, Qux1_r)
                    if info != 0:
                        return False
                else:
                    if _dpotrf(Quu_r)[1] != 0:
                        return False
                    try:
                        Gt = self._box_gains(Quu_r, Qux1_r, U[i], None if k_prev is None else k_prev[i])
                    except np.linalg.LinAlgError:
                        return False
                Gs[i] = Gt
                Gt.dot(NFt, out=Sb)
                Qt.dot(St, out=Z)
                np.subtract(Zx, Gt.T.dot(Zu), out=RV)
        self._G[...] = Gs
        return bool(np.all(np.isfinite(self._G)) and np.all(np.isfinite(RV)))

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
            Quu_r = self._Q[:, nx + 1 :, nx + 1 :]
            if mu > 0:
                Quu_r = Quu_r + mu * self._E[:, :, nx + 1 :]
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
