"""Discrete-time dynamics models for trajectory optimisation.

A :class:`Dynamics` maps a state ``x (..., nx)`` and a control ``u (..., nu)`` at step ``t`` to the next state.
Its Jacobians are evaluated for the whole horizon at once (:meth:`Dynamics.jacobians`), so that the iLQR's
only sequential parts are the Riccati sweep and the rollouts.

:class:`LinearDynamics` (x' = A x + B u + c, possibly time-varying) is what the impedance model of the
reaching motion builds on (:meth:`rtg.trajectory.ImpedanceDMP.linear_dynamics`).
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

from rtg.errors import TrajectoryError

__all__ = ["Dynamics", "LinearDynamics"]


def _as_finite(name: str, a: np.ndarray | list | float) -> np.ndarray:
    arr = np.asarray(a, dtype=np.float64)
    if not np.all(np.isfinite(arr)):
        raise TrajectoryError(f"{name}: expected finite values, found NaN or Inf")
    return arr


class Dynamics(ABC):
    """Discrete-time dynamics x_{t+1} = f(x_t, u_t, t).

    Subclasses set :attr:`nx`, :attr:`nu` and :attr:`horizon_max` (``None`` when time-invariant) and implement
    :meth:`step` (which must broadcast over leading batch dimensions) and :meth:`jacobians`; they may give
    :meth:`rollout_policy` a faster route without a control box (:meth:`_unclipped_policy_rollout`).
    """

    nx: int
    nu: int
    horizon_max: int | None = None

    @abstractmethod
    def step(self, x: np.ndarray, u: np.ndarray, t: int) -> np.ndarray:
        """Next state.

        Args:
            x: (..., nx) float64 states at step t.
            u: (..., nu) float64 controls at step t.
            t: time index, 0 ≤ t < horizon.

        Returns:
            (..., nx) float64 states at step t + 1.
        """

    @abstractmethod
    def jacobians(self, X: np.ndarray, U: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Jacobians along a trajectory, for all steps at once.

        Args:
            X: (T+1, nx) states.
            U: (T, nu) controls.

        Returns:
            f_x (T, nx, nx) and f_u (T, nx, nu): ∂x_{t+1}/∂x_t and ∂x_{t+1}/∂u_t.
        """

    def rollout(self, x0: np.ndarray, U: np.ndarray) -> np.ndarray:
        """Open-loop rollout.

        Args:
            x0: (..., nx) initial state(s).
            U: (..., T, nu) controls.

        Returns:
            (..., T+1, nx) states, X[..., 0] = x0.
        """
        T = U.shape[-2]
        X = np.empty(U.shape[:-2] + (T + 1, self.nx))
        X[..., 0, :] = x0
        for t in range(T):
            X[..., t + 1, :] = self.step(X[..., t, :], U[..., t, :], t)
        return X

    def rollout_policy(
        self,
        x0: np.ndarray,
        Xbar: np.ndarray,
        Ubar: np.ndarray,
        K: np.ndarray,
        k: np.ndarray,
        alphas: np.ndarray,
        u_min: np.ndarray | None = None,
        u_max: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Closed-loop rollouts of u_t = clip(ū_t + α k_t + K_t (x_t − x̄_t)) for several step sizes at once.

        Args:
            x0: (nx,) initial state.
            Xbar, Ubar: (T+1, nx), (T, nu) nominal trajectory.
            K, k: (T, nu, nx), (T, nu) feedback gains and feed-forward steps.
            alphas: (N,) line-search step sizes.
            u_min, u_max: (nu,) control box or None.

        Returns:
            X (N, T+1, nx) and U (N, T, nu).
        """
        if u_min is None:
            closed_form = self._unclipped_policy_rollout(x0, Xbar, Ubar, K, k, alphas)
            if closed_form is not None:
                return closed_form
        T = Ubar.shape[0]
        N = alphas.shape[0]
        X = np.empty((N, T + 1, self.nx))
        U = np.empty((N, T, self.nu))
        X[:, 0] = x0
        a = alphas[:, None]
        for t in range(T):
            u = Ubar[t] + a * k[t] + (X[:, t] - Xbar[t]) @ K[t].T
            if u_min is not None:
                np.clip(u, u_min, u_max, out=u)
            U[:, t] = u
            X[:, t + 1] = self.step(X[:, t], u, t)
        return X, U

    def _unclipped_policy_rollout(
        self, x0: np.ndarray, Xbar: np.ndarray, Ubar: np.ndarray, K: np.ndarray, k: np.ndarray, alphas: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray] | None:
        """The rollouts of :meth:`rollout_policy` without a control box, (X, U), by a faster route than the
        step-by-step loop, or ``None`` (the default): the loop. Arguments as :meth:`rollout_policy`."""
        return None


class LinearDynamics(Dynamics):
    """Affine, possibly time-varying dynamics x_{t+1} = A_t x_t + B_t u_t + c_t.

    Args:
        A: (nx, nx) or (T, nx, nx) state matrix.
        B: (nx, nu) or (T, nx, nu) control matrix.
        c: None (zero), (nx,) or (T, nx) affine term.

    Raises:
        TrajectoryError: shapes disagree, time-varying lengths differ, or values are not finite.
    """

    def __init__(self, A: np.ndarray, B: np.ndarray, c: np.ndarray | None = None) -> None:
        A = _as_finite("LinearDynamics A", A)
        B = _as_finite("LinearDynamics B", B)
        if A.ndim not in (2, 3) or A.shape[-1] != A.shape[-2]:
            raise TrajectoryError(f"LinearDynamics A: expected (nx, nx) or (T, nx, nx), found shape {A.shape}")
        nx = A.shape[-1]
        if B.ndim not in (2, 3) or B.shape[-2] != nx:
            raise TrajectoryError(f"LinearDynamics B: expected ({nx}, nu) or (T, {nx}, nu), found shape {B.shape}")
        nu = B.shape[-1]
        if nu < 1 or nx < 1:
            raise TrajectoryError(f"LinearDynamics: expected nx ≥ 1 and nu ≥ 1, found nx={nx}, nu={nu}")
        if c is None:
            c = np.zeros(nx)
        c = _as_finite("LinearDynamics c", c)
        if c.ndim not in (1, 2) or c.shape[-1] != nx:
            raise TrajectoryError(f"LinearDynamics c: expected ({nx},) or (T, {nx}), found shape {c.shape}")
        lengths = {a.shape[0] for a, nd in ((A, 3), (B, 3), (c, 2)) if a.ndim == nd}
        if len(lengths) > 1:
            raise TrajectoryError(f"LinearDynamics: time-varying A, B, c must share their length T, found {lengths}")
        self.nx, self.nu = nx, nu
        self.horizon_max = lengths.pop() if lengths else None
        self.time_varying = self.horizon_max is not None
        T = self.horizon_max or 1
        # Stacked (T, ...) views: indexing is uniform whether or not the model varies in time.
        self.A = np.ascontiguousarray(np.broadcast_to(A, (T, nx, nx)) if A.ndim == 2 else A)
        self.B = np.ascontiguousarray(np.broadcast_to(B, (T, nx, nu)) if B.ndim == 2 else B)
        self.c = np.ascontiguousarray(np.broadcast_to(c, (T, nx)) if c.ndim == 1 else c)
        self._AT = np.ascontiguousarray(np.swapaxes(self.A, 1, 2))
        self._BT = np.ascontiguousarray(np.swapaxes(self.B, 1, 2))

    def _i(self, t: int) -> int:
        return t if self.time_varying else 0

    def step(self, x: np.ndarray, u: np.ndarray, t: int) -> np.ndarray:
        i = self._i(t)
        return x @ self._AT[i] + u @ self._BT[i] + self.c[i]

    def _stack(self, arr: np.ndarray, T: int) -> np.ndarray:
        if self.time_varying:
            if T > self.horizon_max:
                raise TrajectoryError(f"LinearDynamics: horizon {T} exceeds the model's length {self.horizon_max}")
            return arr[:T]
        return np.broadcast_to(arr[0], (T,) + arr.shape[1:])

    def jacobians(self, X: np.ndarray, U: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        T = U.shape[0]
        return self._stack(self.A, T), self._stack(self.B, T)

    def rollout(self, x0: np.ndarray, U: np.ndarray) -> np.ndarray:
        T = U.shape[-2]
        # Vectorise the input part over the horizon: d_t = B_t u_t + c_t; the recursion is then one product.
        D = np.einsum("tij,...tj->...ti", self._stack(self.B, T), U) + self._stack(self.c, T)
        AT = self._stack(self._AT, T)
        if U.ndim == 2:  # one trajectory: the lean loop, one product per step on the augmented state [x, 1]
            nx = self.nx
            M = np.empty((T, nx + 1, nx))  # x_{t+1} = [x_t, 1] @ [[A_tᵀ], [d_t]]
            M[:, :nx] = AT
            M[:, nx] = D
            Xa = np.empty((T + 1, nx + 1))
            Xa[:, nx] = 1.0
            Xa[0, :nx] = x0
            rows, outs, Ms = list(Xa), [r[:nx] for r in Xa], list(M)
            for t in range(T):
                rows[t].dot(Ms[t], out=outs[t + 1])
            return np.ascontiguousarray(Xa[:, :nx])
        X = np.empty(U.shape[:-2] + (T + 1, self.nx))
        X[..., 0, :] = x0
        for t in range(T):
            X[..., t + 1, :] = X[..., t, :] @ AT[t] + D[..., t, :]
        return X

    def _unclipped_policy_rollout(
        self, x0: np.ndarray, Xbar: np.ndarray, Ubar: np.ndarray, K: np.ndarray, k: np.ndarray, alphas: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        # Without clipping the closed loop is affine: x_{t+1} = (A + B K) x_t + b0_t + α b1_t and
        # u_t = K_t x_t + (ū_t − K_t x̄_t) + α k_t, with the matrices and offsets computed for all t at once.
        # The loop is one product per step on the augmented rows z = [x_t, 1, α, u_{t-1}] for all step sizes:
        # z_{t+1} = z_t @ [[A_clᵀ, 0, 0, K_tᵀ], [b0_t, 1, 0, ū_t − K_t x̄_t], [b1_t, 0, 1, k_t], [0, 0, 0, 0]].
        T = Ubar.shape[0]
        N, nx, nu = alphas.shape[0], self.nx, self.nu
        A, B, c = self._stack(self.A, T), self._stack(self.B, T), self._stack(self.c, T)
        u0 = Ubar - (K @ Xbar[:-1, :, None])[..., 0]
        M = np.zeros((T, nx + 2 + nu, nx + 2 + nu))
        M[:, :nx, :nx] = np.swapaxes(A + B @ K, 1, 2)
        M[:, nx, :nx] = (B @ u0[:, :, None])[..., 0] + c
        M[:, nx + 1, :nx] = (B @ k[:, :, None])[..., 0]
        M[:, nx, nx] = 1.0
        M[:, nx + 1, nx + 1] = 1.0
        M[:, :nx, nx + 2 :] = np.swapaxes(K, 1, 2)
        M[:, nx, nx + 2 :] = u0
        M[:, nx + 1, nx + 2 :] = k
        Za = np.empty((T + 1, N, nx + 2 + nu))
        Za[0, :, :nx] = x0
        Za[0, :, nx] = 1.0
        Za[0, :, nx + 1] = alphas
        Za[0, :, nx + 2 :] = 0.0
        rows, Ms = list(Za), list(M)
        for t in range(T):
            rows[t].dot(Ms[t], out=rows[t + 1])
        X = np.ascontiguousarray(np.swapaxes(Za[:, :, :nx], 0, 1))
        U = np.ascontiguousarray(np.swapaxes(Za[1:, :, nx + 2 :], 0, 1))
        return X, U
