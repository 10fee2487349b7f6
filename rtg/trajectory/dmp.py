"""Impedance-form dynamic movement primitive for the reaching motion (Cartesian TCP position, 3-D).

The slides' forward model M ẍ + C ẋ + K(x − x_g) = f(s) + u is Ijspeert's DMP (Neural Computation 2013)
τż = α_z(β_z(g − y) − z) + f, τẏ = z written as an impedance: M = τ², C = α_z τ, K = α_z β_z,
with α_z = 25 and β_z = α_z / 4 (critical damping). τ is the movement duration.

* **Phase.** τṡ = −α_s s, s(0) = 1, α_s = −ln 0.01 so that s(τ) = 0.01. The forcing term carries the factor s,
  so it vanishes as s → 0 and the spring–damper brings the motion to rest at x_g whatever the weights.
* **Forcing term.** f(s) = ‖g − x0‖ · R(g − x0) · (Σ_i ψ_i(s) w_i / Σ_i ψ_i(s)) · s with Gaussian basis
  functions ψ_i(s) = exp(−h_i (s − c_i)²), centres c_i spaced evenly in time (exp(−α_s i/(n−1))) and widths
  h_i = n^1.5 / (c_i α_s) (the pydmps heuristic).
* **Goal scaling.** Ijspeert's per-axis factor (g − x0) breaks down when one component of g − x0 is near
  zero (that axis loses its whole shape) and mirrors the shape when a component changes sign. Here the
  weights live in a *reach frame* and are scaled by the distance: R(d) = [d̂, ê2, ê3] with d̂ = d/‖d‖ and ê3 the
  world-up axis made orthogonal to d̂ (ê2 = ê3 × d̂); so the "lift" of a demonstration stays a lift towards
  world up for any new start and goal, and the forward bend stays along the new direction. When d is
  within 2.6° of vertical the world x axis replaces up. When ‖g − x0‖ < 1e-9 m the forcing term is zero and
  the model just holds x_g.
* **Fit.** Every demonstration (t_i, x_i) of any length is time-normalised by its own duration τ_i, its
  forcing target F = τ_i² ẍ + α_z τ_i ẋ + K (x − g_i) (finite-difference derivatives) is rotated into its
  reach frame and divided by ‖g_i − x0_i‖, and one ridge regression over all samples of all demonstrations
  (each demonstration weighted equally, whatever its length) gives the weights: the demonstrations are
  averaged in the fit.
* **Discretisation.** The state [x, ẋ] is advanced by the exact zero-order-hold discretisation (matrix
  exponential) of the linear impedance model with f and u held over each step at the mid-step phase; this is
  the :class:`LinearDynamics` that the iLQR optimises (:meth:`ImpedanceDMP.linear_dynamics`), so the DMP's
  rollout with u = 0 *is* :meth:`ImpedanceDMP.generate`.
* **Orientation.** Equivalent to a quaternion DMP for point-to-point reaches: the gripper orientation is the
  slerp from q0 to q_goal along the phase, with progress p = 10σ³ − 15σ⁴ + 6σ⁵ where σ = ln s / ln s(τ) (a
  bell-shaped angular speed that starts and ends at rest), so the gripper arrives aligned with the grasp
  exactly at t = τ and stays aligned.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from rtg.errors import ConfigError, TrajectoryError
from rtg.trajectory.dynamics import LinearDynamics
from rtg.trajectory.rotations import slerp
from rtg.trajectory.types import Trajectory

__all__ = ["ImpedanceDMP", "expm_small", "reach_frame", "validate_demo"]

_UP = np.array([0.0, 0.0, 1.0])


def expm_small(A: np.ndarray, terms: int = 18) -> np.ndarray:
    """Matrix exponential of a small square matrix by scaling and squaring of its Taylor series.

    (scipy.linalg.expm costs milliseconds per call on a 3 × 3 matrix; this costs microseconds.) The matrix
    is scaled to a 1-norm ≤ 0.5, where 18 Taylor terms are exact to double precision, then squared back.
    """
    A = np.asarray(A, dtype=np.float64)
    norm = float(np.abs(A).sum(axis=0).max())
    s = max(0, int(np.ceil(np.log2(norm / 0.5)))) if norm > 0 else 0
    B = A / (2.0**s)
    E = np.eye(A.shape[0])
    term = np.eye(A.shape[0])
    for k in range(1, terms + 1):
        term = term @ B / k
        E = E + term
    for _ in range(s):
        E = E @ E
    return E


def reach_frame(d: np.ndarray) -> np.ndarray:
    """Rotation (3, 3) whose columns are the reach frame of direction d (3,): [d̂, ê2, ê3], ê3 ≈ world up."""
    n = float(np.linalg.norm(d))
    if n < 1e-12:
        return np.eye(3)
    e1 = d / n
    ref = _UP if abs(e1 @ _UP) < 0.999 else np.array([1.0, 0.0, 0.0])
    e3 = ref - (ref @ e1) * e1
    e3 /= np.linalg.norm(e3)
    e2 = np.cross(e3, e1)
    return np.stack([e1, e2, e3], axis=1)


def validate_demo(i: int, demo: tuple[np.ndarray, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Check one demonstration (t (T,), x (T, 3)); returns float64 copies. Raises TrajectoryError."""
    try:
        t, x = demo
    except (TypeError, ValueError) as exc:
        raise TrajectoryError(f"demos[{i}]: expected a pair (t (T,), x (T, 3)), found {type(demo).__name__}") from exc
    t = np.asarray(t, dtype=np.float64)
    x = np.asarray(x, dtype=np.float64)
    if t.ndim != 1 or x.ndim != 2 or x.shape != (t.shape[0], 3):
        raise TrajectoryError(
            f"demos[{i}]: expected t (T,) and x (T, 3) with the same T, found {t.shape} and {x.shape}"
        )
    if t.shape[0] < 3:
        raise TrajectoryError(f"demos[{i}]: expected at least 3 samples, found {t.shape[0]}")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(x))):
        raise TrajectoryError(f"demos[{i}]: expected finite t and x, found NaN or Inf")
    if np.any(np.diff(t) <= 0):
        raise TrajectoryError(f"demos[{i}]: expected strictly increasing times t")
    if np.linalg.norm(x[-1] - x[0]) < 1e-6:
        raise TrajectoryError(f"demos[{i}]: start and end coincide (‖g − x0‖ < 1e-6 m): no reach to learn")
    return t, x


class ImpedanceDMP:
    """Impedance DMP M ẍ + C ẋ + K(x − x_g) = f(s) + u (see the module docstring).

    Args:
        n_basis: number of Gaussian basis functions (≥ 2).
        alpha_z: α_z > 0 (25).
        beta_z: β_z > 0; None for α_z / 4 (critical damping).
        alpha_s: phase decay α_s > 0; None for −ln 0.01.
        ridge: ridge regularisation λ ≥ 0 of the weight regression.

    Fitted attributes:
        weights_: (n_basis, 3) weights in the reach frame, per metre of reach.
        n_demos_: number of demonstrations fitted.
        durations_: (n_demos_,) their durations, s.
        fit_rmse_: (n_demos_,) RMSE of each demonstration's reproduction, m.
        extents_: (n_demos_,) bounding-box diagonal of each demonstration, m.
    """

    def __init__(
        self,
        n_basis: int = 30,
        alpha_z: float = 25.0,
        beta_z: float | None = None,
        alpha_s: float | None = None,
        ridge: float = 1e-8,
    ) -> None:
        if not isinstance(n_basis, (int, np.integer)) or n_basis < 2:
            raise ConfigError(f"ImpedanceDMP n_basis: expected an int ≥ 2, found {n_basis!r}")
        beta_z = alpha_z / 4.0 if beta_z is None else beta_z
        alpha_s = -np.log(0.01) if alpha_s is None else alpha_s
        for name, v in (("alpha_z", alpha_z), ("beta_z", beta_z), ("alpha_s", alpha_s)):
            if not (np.isfinite(v) and v > 0):
                raise ConfigError(f"ImpedanceDMP {name}: expected a finite value > 0, found {v!r}")
        if not (ridge >= 0):
            raise ConfigError(f"ImpedanceDMP ridge: expected ≥ 0, found {ridge!r}")
        self.n_basis = int(n_basis)
        self.alpha_z = float(alpha_z)
        self.beta_z = float(beta_z)
        self.alpha_s = float(alpha_s)
        self.ridge = float(ridge)
        self.centres = np.exp(-self.alpha_s * np.linspace(0.0, 1.0, self.n_basis))
        self.widths = self.n_basis**1.5 / self.centres / self.alpha_s

    # --------------------------------------------------------------- model
    @property
    def stiffness(self) -> float:
        """K = α_z β_z (per unit M = τ²)."""
        return self.alpha_z * self.beta_z

    def impedance(self, tau: float) -> tuple[float, float, float]:
        """(M, C, K) = (τ², α_z τ, α_z β_z) for duration τ > 0, s."""
        if not (np.isfinite(tau) and tau > 0):
            raise TrajectoryError(
                f"ImpedanceDMP duration: expected a finite value > 0 s, found {tau!r} (M = τ² singular)"
            )
        return tau * tau, self.alpha_z * tau, self.stiffness

    def phase(self, t: np.ndarray, tau: float) -> np.ndarray:
        """s(t) = exp(−α_s t / τ): (N,) → (N,)."""
        return np.exp(-self.alpha_s * np.asarray(t, dtype=np.float64) / tau)

    def features(self, s: np.ndarray) -> np.ndarray:
        """Normalised basis times phase, Σ-normalised ψ_i(s) · s: (N,) → (N, n_basis)."""
        s = np.asarray(s, dtype=np.float64)
        psi = np.exp(-self.widths * (s[:, None] - self.centres) ** 2)
        return psi / np.maximum(psi.sum(axis=1, keepdims=True), 1e-300) * s[:, None]

    def _check_fitted(self) -> None:
        if not hasattr(self, "weights_"):
            raise TrajectoryError("ImpedanceDMP: not fitted; call fit(demos) or set_weights(w) first")

    def set_weights(self, weights: np.ndarray) -> ImpedanceDMP:
        """Use given weights (n_basis, 3) (reach frame, per metre) instead of fitting."""
        w = np.asarray(weights, dtype=np.float64)
        if w.shape != (self.n_basis, 3) or not np.all(np.isfinite(w)):
            raise TrajectoryError(f"ImpedanceDMP weights: expected finite ({self.n_basis}, 3), found {w.shape}")
        self.weights_ = w.copy()
        return self

    def forcing(self, s: np.ndarray, x0: np.ndarray, goal: np.ndarray) -> np.ndarray:
        """World-frame forcing f(s) for a reach x0 → goal: s (N,) → (N, 3)."""
        self._check_fitted()
        d = np.asarray(goal, dtype=np.float64) - np.asarray(x0, dtype=np.float64)
        D = float(np.linalg.norm(d))
        if D < 1e-9:
            return np.zeros((np.shape(s)[0], 3))
        return D * (self.features(s) @ self.weights_) @ reach_frame(d).T

    # --------------------------------------------------------------- fit
    def fit(self, demos: Sequence[tuple[np.ndarray, np.ndarray]]) -> ImpedanceDMP:
        """Fit the weights to demonstrations by one ridge regression over all of them.

        Args:
            demos: list of (t (T_i,), x (T_i, 3)) in seconds and metres, any lengths T_i ≥ 3; each starts at
                its x0 = x[0] and ends at its goal g = x[-1].

        Returns:
            self.

        Raises:
            TrajectoryError: no demos, mismatched shapes, fewer than 3 samples, NaN/Inf, non-increasing
                times, or a demonstration that does not move.
        """
        if demos is None or len(demos) == 0:
            raise TrajectoryError("ImpedanceDMP.fit demos: expected at least one demonstration, found none")
        checked = [validate_demo(i, d) for i, d in enumerate(demos)]
        rows, targets, wts = [], [], []
        for t, x in checked:
            t = t - t[0]
            tau = float(t[-1])
            M, C, K = self.impedance(tau)
            xd = np.gradient(x, t, axis=0, edge_order=2)
            xdd = np.gradient(xd, t, axis=0, edge_order=2)
            x0, g = x[0], x[-1]
            F = M * xdd + C * xd + K * (x - g)
            d = g - x0
            Fc = F @ reach_frame(d) / np.linalg.norm(d)
            rows.append(self.features(self.phase(t, tau)))
            targets.append(Fc)
            wts.append(np.full(t.shape[0], 1.0 / t.shape[0]))
        Phi = np.concatenate(rows)
        Y = np.concatenate(targets)
        w = np.concatenate(wts)
        A = Phi.T @ (w[:, None] * Phi)
        A[np.diag_indices_from(A)] += self.ridge * np.trace(A) / self.n_basis + 1e-14
        self.weights_ = np.linalg.solve(A, Phi.T @ (w[:, None] * Y))
        self.n_demos_ = len(checked)
        self.durations_ = np.array([t[-1] - t[0] for t, _ in checked])
        self.extents_ = np.array([np.linalg.norm(x.max(axis=0) - x.min(axis=0)) for _, x in checked])
        self.fit_rmse_ = np.array([self.reproduction_rmse(t, x) for t, x in checked])
        return self

    def reproduction_rmse(self, t: np.ndarray, x: np.ndarray) -> float:
        """RMSE (m) between a demonstration (t (T,), x (T, 3)) and the DMP run from its start to its end."""
        t = np.asarray(t, dtype=np.float64) - t[0]
        tau = float(t[-1])
        dt = min(0.01, tau / 50)
        traj = self.generate(x[0], x[-1], tau, dt)
        xi = np.stack([np.interp(t, traj.t, traj.x[:, j]) for j in range(3)], axis=1)
        return float(np.sqrt(np.mean(np.sum((xi - x) ** 2, axis=1))))

    # --------------------------------------------------------------- generate
    def _discrete(self, tau: float, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """Exact ZOH discretisation of [x, ẋ]' = Ac [x, ẋ] + Bc (f + u + K g): A_d (6, 6), B_d (6, 3)."""
        M, C, K = self.impedance(tau)
        Ac = np.array([[0.0, 1.0], [-K / M, -C / M]])
        Bc = np.array([[0.0], [1.0 / M]])
        aug = np.zeros((3, 3))
        aug[:2, :2] = Ac
        aug[:2, 2:] = Bc
        E = expm_small(aug * dt)
        Ad1, Bd1 = E[:2, :2], E[:2, 2:]
        I3 = np.eye(3)
        return np.kron(Ad1, I3), np.kron(Bd1, I3)

    def _check_reach(
        self, x0: np.ndarray, goal: np.ndarray, duration: float, dt: float
    ) -> tuple[np.ndarray, np.ndarray, int]:
        x0 = np.asarray(x0, dtype=np.float64)
        goal = np.asarray(goal, dtype=np.float64)
        for name, v in (("x0", x0), ("goal", goal)):
            if v.shape != (3,) or not np.all(np.isfinite(v)):
                raise TrajectoryError(f"ImpedanceDMP {name}: expected a finite (3,) position, m, found {v.shape}")
        if not (np.isfinite(duration) and duration > 0):
            raise TrajectoryError(f"ImpedanceDMP duration: expected > 0 s, found {duration!r}")
        if not (np.isfinite(dt) and 0 < dt <= duration):
            raise TrajectoryError(f"ImpedanceDMP dt: expected 0 < dt ≤ duration={duration}, found {dt!r}")
        return x0, goal, int(round(duration / dt))

    def linear_dynamics(
        self, x0: np.ndarray, goal: np.ndarray, duration: float, dt: float, tau: float | None = None
    ) -> tuple[LinearDynamics, np.ndarray]:
        """The discretised impedance model with the learned forcing term, as a :class:`LinearDynamics`.

        State [x, ẋ] (6,), control u (3,) (a force in the units of M ẍ), affine term
        c_t = B_d (f(s_t) + K x_g) with s_t the mid-step phase.

        Args:
            x0: (3,) start position, m. goal: (3,) goal x_g, m.
            duration: s; the horizon is T = round(duration / dt) steps. dt: step, s.
            tau: DMP time constant, s (None: the duration).

        Returns:
            (dynamics, s) with s (T,) the phase at each step's middle.
        """
        x0, goal, T = self._check_reach(x0, goal, duration, dt)
        tau = float(duration) if tau is None else float(tau)
        Ad, Bd = self._discrete(tau, dt)
        s_mid = self.phase((np.arange(T) + 0.5) * dt, tau)
        f = self.forcing(s_mid, x0, goal)
        c = (f + self.stiffness * goal) @ Bd.T
        return LinearDynamics(Ad, Bd, c), s_mid

    def generate(
        self,
        x0: np.ndarray,
        goal: np.ndarray,
        duration: float,
        dt: float,
        *,
        q0: np.ndarray | None = None,
        q_goal: np.ndarray | None = None,
        tau: float | None = None,
        xd0: np.ndarray | None = None,
    ) -> Trajectory:
        """Roll the DMP out (u = 0) from x0 at rest towards goal.

        Args:
            x0: (3,) start, m, world frame. goal: (3,) goal x_g, m.
            duration: length of the returned motion, s (T = round(duration/dt) steps, T + 1 samples).
            dt: sample step, s.
            q0, q_goal: (4,) start and goal orientations (x, y, z, w); both or neither.
            tau: DMP time constant, s (None: the duration). A longer duration than τ shows the motion at rest.
            xd0: (3,) initial velocity, m/s (None: at rest).

        Returns:
            :class:`Trajectory` with t, x, xd, xdd, phase s and (if given) q.
        """
        dyn, _ = self.linear_dynamics(x0, goal, duration, dt, tau)
        tau = float(duration) if tau is None else float(tau)
        T = dyn.c.shape[0]
        z0 = np.concatenate([np.asarray(x0, float), np.zeros(3) if xd0 is None else np.asarray(xd0, float)])
        Z = dyn.rollout(z0, np.zeros((T, 3)))
        t = np.arange(T + 1) * dt
        s = self.phase(t, tau)
        M, C, K = self.impedance(tau)
        goal = np.asarray(goal, float)
        xdd = (self.forcing(s, x0, goal) - C * Z[:, 3:] - K * (Z[:, :3] - goal)) / M
        q = None
        if (q0 is None) != (q_goal is None):
            raise TrajectoryError("ImpedanceDMP.generate: give both q0 and q_goal or neither")
        if q0 is not None:
            q = slerp(q0, q_goal, self.orientation_progress(t, tau))
        return Trajectory(t=t, x=Z[:, :3].copy(), xd=Z[:, 3:].copy(), xdd=xdd, q=q, s=s)

    def orientation_progress(self, t: np.ndarray, tau: float) -> np.ndarray:
        """Slerp parameter p(σ) = 10σ³ − 15σ⁴ + 6σ⁵, σ = ln s / ln s(τ) clipped to [0, 1]: (N,) → (N,)."""
        s = self.phase(t, tau)
        sig = np.clip(np.log(s) / (-self.alpha_s), 0.0, 1.0)
        return sig**3 * (10 - 15 * sig + 6 * sig**2)
