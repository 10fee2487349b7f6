"""Gaussian-process regression for black-box search (NumPy / SciPy only).

The model is a zero-mean GP on *standardised* outputs over inputs scaled to the unit cube:

* inputs: ``u = (x − low) / (high − low)`` per dimension, from the ``bounds`` given at construction;
* outputs: ``ỹ = (y − mean(y)) / std(y)`` (population std, as scikit-learn's ``normalize_y=True``);
* kernel: ``k(u, u') = s² · m(r) + σₙ² · δ(u, u')`` with ARD distance
  ``r² = Σᵢ dᵢ(uᵢ, u'ᵢ)² / ℓᵢ²`` and ``m`` the Matérn-5/2 (default) or squared-exponential (RBF) profile.

Periodic dimensions. For a dimension with period ``p`` (in the units of ``x``), the per-dimension distance is
the chord of the embedding ``x ↦ (cos 2πx/p, sin 2πx/p)`` rescaled to unit-cube units,
``dᵢ = p / (π (highᵢ − lowᵢ)) · |sin(π (xᵢ − x'ᵢ) / p)|``, which equals ``|uᵢ − u'ᵢ|`` for small
differences and is exactly invariant under ``xᵢ → xᵢ + p``. It is the Euclidean distance of a (scaled)
circle embedding, so the kernel stays positive definite. For a parallel-jaw angle θ ∈ [−π/2, π/2) use
``period = π``: θ = −π/2 and θ = π/2 are then the same grasp.

Hyperparameters ``(log ℓ₁ … log ℓ_d, log s², log σₙ²)`` maximise the log marginal likelihood (plus an
optional weak log-normal prior on the length scales) by multi-start L-BFGS-B with analytic gradients, inside
box bounds in log space. The Cholesky factorisation escalates a diagonal jitter when the matrix is
numerically singular (e.g. duplicated inputs with no noise); the jitter used is kept in ``jitter_``.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.optimize

from rtg.errors import ConfigError, InputError, SearchError

__all__ = ["GPConfig", "GaussianProcess", "as_bounds"]

_SQRT5 = np.sqrt(5.0)
_potrf = scipy.linalg.lapack.dpotrf
_potrs = scipy.linalg.lapack.dpotrs
_LOG2PI = np.log(2.0 * np.pi)


@functools.lru_cache(maxsize=8)
def _upper_mask(n: int) -> np.ndarray:
    """(n, n) bool, True strictly above the diagonal (read-only, cached per size)."""
    m = np.triu(np.ones((n, n), dtype=bool), 1)
    m.flags.writeable = False
    return m


@functools.lru_cache(maxsize=8)
def _triangle(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Flat indices into an (n, n) C-ordered matrix of its upper triangle (diagonal included), row by row,
    and of the mirrored entries: two (n (n + 1) / 2,) int arrays (read-only, cached per size)."""
    i, j = np.triu_indices(n)
    up, lo = i * n + j, j * n + i
    up.flags.writeable = False
    lo.flags.writeable = False
    return up, lo


def _mirror(v: np.ndarray, up: np.ndarray, lo: np.ndarray, n: int) -> np.ndarray:
    """The symmetric (n, n) matrix whose upper triangle (flat indices ``up``) and its mirror (``lo``) hold v."""
    out = np.empty(n * n)
    out[up] = v
    out[lo] = v
    return out.reshape(n, n)


def as_bounds(bounds: object, name: str = "bounds") -> np.ndarray:
    """Validate and return search bounds as a float64 ``(d, 2)`` array of ``[low, high]`` rows.

    Raises:
        SearchError: wrong shape, non-finite values or ``low >= high`` in some row (names the row).
    """
    b = np.asarray(bounds, dtype=np.float64)
    if b.ndim != 2 or b.shape[1] != 2 or b.shape[0] < 1:
        raise SearchError(f"{name}: expected an array of shape (d, 2) with rows [low, high], found shape {b.shape}")
    if not np.all(np.isfinite(b)):
        raise SearchError(f"{name}: expected finite values, found {b.tolist()}")
    bad = np.nonzero(b[:, 0] >= b[:, 1])[0]
    if bad.size:
        i = int(bad[0])
        raise SearchError(f"{name}[{i}]: expected low < high, found low={b[i, 0]!r} >= high={b[i, 1]!r}")
    return b


def _periods(periodic: object, d: int) -> np.ndarray:
    """Per-dimension periods, ``nan`` for non-periodic dimensions: (d,) float64."""
    out = np.full(d, np.nan)
    if periodic is None:
        return out
    if isinstance(periodic, dict):
        for k, v in periodic.items():
            if not 0 <= int(k) < d:
                raise ConfigError(f"periodic: dimension index in [0, {d}) expected, found {k!r}")
            if not (np.isfinite(v) and v > 0):
                raise ConfigError(f"periodic[{k}]: positive finite period expected, found {v!r}")
            out[int(k)] = float(v)
        return out
    arr = np.asarray(periodic, dtype=np.float64).ravel()
    if arr.shape != (d,):
        raise ConfigError(f"periodic: expected {d} periods (nan or 0 for non-periodic) or a dict, found {arr.shape}")
    for i, v in enumerate(arr):
        if np.isfinite(v) and v > 0:
            out[i] = v
        elif not (np.isnan(v) or v == 0):
            raise ConfigError(f"periodic[{i}]: positive period, 0 or nan expected, found {v!r}")
    return out


@dataclass(frozen=True)
class GPConfig:
    """Settings of :class:`GaussianProcess`.

    Attributes:
        kernel: ``"matern52"`` or ``"rbf"``.
        lengthscale_bounds: (low, high) of every ARD length scale, unit-cube units.
        signal_bounds: (low, high) of the signal variance s², in standardised output units.
        noise_bounds: (low, high) of the noise variance σₙ², in standardised output units.
        lengthscale_prior: (mean, std) of a log-normal prior on each length scale (MAP instead of ML), or
            ``None`` for plain maximum likelihood.
        n_restarts: random restarts of L-BFGS-B besides the warm start / default start.
        max_iter: L-BFGS-B iterations per start.
        jitter_initial: first jitter tried, relative to the mean diagonal of K.
        jitter_max: largest relative jitter before :class:`SearchError`.
    """

    kernel: str = "matern52"
    lengthscale_bounds: tuple[float, float] = (0.02, 5.0)
    signal_bounds: tuple[float, float] = (0.05, 20.0)
    noise_bounds: tuple[float, float] = (1e-6, 0.5)
    lengthscale_prior: tuple[float, float] | None = (float(np.log(0.3)), 1.5)
    n_restarts: int = 2
    max_iter: int = 40
    jitter_initial: float = 1e-10
    jitter_max: float = 1e-2

    def __post_init__(self) -> None:
        if self.kernel not in ("matern52", "rbf"):
            raise ConfigError(f"GPConfig.kernel: expected 'matern52' or 'rbf', found {self.kernel!r}")
        for name in ("lengthscale_bounds", "signal_bounds", "noise_bounds"):
            lo, hi = getattr(self, name)
            if not (0 < lo < hi < np.inf):
                raise ConfigError(f"GPConfig.{name}: expected 0 < low < high < inf, found ({lo}, {hi})")
        if self.lengthscale_prior is not None and not self.lengthscale_prior[1] > 0:
            raise ConfigError(f"GPConfig.lengthscale_prior: expected std > 0, found {self.lengthscale_prior}")
        if self.n_restarts < 0 or self.max_iter < 1:
            raise ConfigError(f"GPConfig: n_restarts >= 0 and max_iter >= 1 expected, found {self.n_restarts}, "
                              f"{self.max_iter}")
        if not 0 < self.jitter_initial <= self.jitter_max:
            raise ConfigError(f"GPConfig: 0 < jitter_initial <= jitter_max expected, found {self.jitter_initial}, "
                              f"{self.jitter_max}")


class GaussianProcess:
    """Exact GP regression with a Matérn-5/2 / RBF ARD kernel, standardised outputs and unit-cube inputs.

    Args:
        bounds: (d, 2) float, ``[low, high]`` per input dimension, the units of ``X``.
        periodic: periods per dimension, in the units of ``X``: a (d,) sequence with ``nan``/0 for
            non-periodic dimensions, or a dict ``{dim: period}``; ``None`` for none.
        config: :class:`GPConfig`.

    Fitted attributes (after :meth:`fit`): ``lengthscales_`` (d,), ``signal_var_``, ``noise_var_``
    (standardised units), ``y_mean_``, ``y_std_``, ``jitter_`` (absolute jitter added to the diagonal),
    ``lml_`` (log marginal likelihood of the standardised data at the fitted hyperparameters).
    """

    def __init__(self, bounds: object, *, periodic: object = None, config: GPConfig | None = None) -> None:
        self.bounds = as_bounds(bounds)
        self.d = self.bounds.shape[0]
        self.periods = _periods(periodic, self.d)
        self.config = config or GPConfig()
        self._lo = self.bounds[:, 0]
        self._span = self.bounds[:, 1] - self.bounds[:, 0]
        self._per = np.isfinite(self.periods)
        # distance factor for periodic dims: d = c · |sin(π Δx / p)|, c = p / (π span)
        self._pfreq = np.where(self._per, np.pi / np.where(self._per, self.periods, 1.0), 0.0)
        self._pscale = np.where(self._per, 1.0 / (self._pfreq * self._span + ~self._per), 1.0)
        self._idx_lin = np.nonzero(~self._per)[0]
        self._idx_per = np.nonzero(self._per)[0]
        self._ang = 2.0 * self._pfreq[self._idx_per] * self._span[self._idx_per]
        self.lengthscales_ = np.full(self.d, 0.3)
        self.signal_var_ = 1.0
        self.noise_var_ = 1e-4
        self._fitted = False

    # ------------------------------------------------------------------ hyperparameters

    @property
    def log_params(self) -> np.ndarray:
        """Current ``(log ℓ₁ … log ℓ_d, log s², log σₙ²)``: (d+2,) float64."""
        return np.concatenate([np.log(self.lengthscales_), [np.log(self.signal_var_), np.log(self.noise_var_)]])

    def set_params(self, lengthscales: Sequence[float] | np.ndarray, signal_var: float, noise_var: float) -> None:
        """Fix the hyperparameters (unit-cube length scales (d,), standardised variances).

        ``noise_var`` may be 0 (interpolation; the Cholesky jitter then keeps the factorisation stable).
        """
        ls = np.asarray(lengthscales, dtype=np.float64).ravel()
        if ls.shape != (self.d,) or not np.all(ls > 0):
            raise ConfigError(f"lengthscales: expected {self.d} positive values, found {ls.tolist()}")
        if not (signal_var > 0) or not (noise_var >= 0):
            raise ConfigError(f"signal_var > 0 and noise_var >= 0 expected, found {signal_var}, {noise_var}")
        self.lengthscales_ = ls.copy()
        self.signal_var_ = float(signal_var)
        self.noise_var_ = float(noise_var)

    def _log_bounds(self) -> list[tuple[float, float]]:
        c = self.config
        lb = [tuple(np.log(c.lengthscale_bounds))] * self.d
        return lb + [tuple(np.log(c.signal_bounds)), tuple(np.log(c.noise_bounds))]

    # ------------------------------------------------------------------ kernel

    def to_unit(self, X: np.ndarray) -> np.ndarray:
        """Scale inputs (n, d) in bounds units to the unit cube (n, d)."""
        return (np.asarray(X, dtype=np.float64) - self.bounds[:, 0]) / self._span

    def _base_d2(self, A: np.ndarray, B: np.ndarray) -> np.ndarray:
        """Per-dimension squared distances in unit-cube units: (n, m, d) from unit inputs A (n, d), B (m, d)."""
        D = A[:, None, :] - B[None, :, :]
        if self._idx_per.size:
            # Δu · span = Δx;  d = |sin(π Δx / p)| / (π span / p), on the periodic dimensions only
            ip = self._idx_per
            D[..., ip] = np.sin(D[..., ip] * (self._pfreq[ip] * self._span[ip])) * self._pscale[ip]
        return D * D

    def _features(self, A: np.ndarray, ls: np.ndarray) -> np.ndarray:
        """Embedding whose squared Euclidean distances are r²: (n, d') with d' = d + number of periodic dims.

        A periodic dimension becomes ``(c/2ℓ)(cos 2πx/p, sin 2πx/p)`` (chord² = 4 sin²(πΔx/p)), the others ``u/ℓ``.
        Columns: the non-periodic dimensions in order, then the cosines, then the sines of the periodic ones.
        """
        if not self._idx_per.size:
            return A / ls
        lin = A[:, self._idx_lin] / ls[self._idx_lin]
        ang = A[:, self._idx_per] * self._ang
        c = 0.5 * self._pscale[self._idx_per] / ls[self._idx_per]
        return np.hstack([lin, c * np.cos(ang), c * np.sin(ang)])

    def _embed(self, A: np.ndarray, ls_lin: np.ndarray, c: np.ndarray) -> np.ndarray:
        """:meth:`_features` of unit inputs A (n, d) from the per-length-scale factors ``ls_lin`` (the length
        scales of the non-periodic dimensions) and ``c`` (the periodic ones' ``c/2ℓ``): (n, d') float64."""
        nl, npd = self._idx_lin.size, self._idx_per.size
        out = np.empty((A.shape[0], nl + 2 * npd))
        if nl:
            np.divide(A[:, self._idx_lin], ls_lin, out=out[:, :nl])
        ang = A[:, self._idx_per]
        ang *= self._ang
        # cos and sin into contiguous temporaries, as in _features (a transcendental's SIMD loop need not
        # round a strided output alike); the products are exact in any layout
        np.multiply(np.cos(ang), c, out=out[:, nl : nl + npd])
        np.multiply(np.sin(ang), c, out=out[:, nl + npd :])
        return out

    def _features_fitted(self, A: np.ndarray) -> np.ndarray:
        """:meth:`_features` at the fitted length scales (factors cached by :meth:`_factorise`): (n, d')."""
        if not self._idx_per.size:
            return A / self.lengthscales_
        return self._embed(A, self._ls_lin, self._c_per)

    def _cross_r2(self, A: np.ndarray, B: np.ndarray, ls: np.ndarray) -> np.ndarray:
        """r² between unit inputs A (n, d) and B (m, d): (n, m) float64, via one matrix product."""
        FA, FB = self._features(A, ls), self._features(B, ls)
        r2 = np.sum(FA * FA, axis=1)[:, None] + np.sum(FB * FB, axis=1)[None, :] - 2.0 * (FA @ FB.T)
        return np.maximum(r2, 0.0)

    def _profile(self, r2: np.ndarray) -> np.ndarray:
        if self.config.kernel == "rbf":
            return np.exp(-0.5 * r2)
        r = np.sqrt(np.maximum(r2, 0.0))
        t = _SQRT5 * r
        out = 1.0 + t
        out += (5.0 / 3.0) * r2
        np.negative(t, out=t)
        out *= np.exp(t, out=t)  # (1 + √5 r + 5r²/3) · exp(−√5 r)
        return out

    def _profile_inplace(self, r2: np.ndarray) -> np.ndarray:
        """:meth:`_profile` of r2 ≥ 0 (m, n), overwriting r2 (the same floating-point operations)."""
        if self.config.kernel == "rbf":
            r2 *= -0.5
            return np.exp(r2, out=r2)
        t = np.sqrt(r2)
        t *= _SQRT5
        out = 1.0 + t
        r2 *= 5.0 / 3.0
        out += r2
        np.negative(t, out=t)
        out *= np.exp(t, out=t)
        return out

    def _kernel_unit(self, A: np.ndarray, B: np.ndarray, ls: np.ndarray, s2: float) -> np.ndarray:
        return s2 * self._profile(self._cross_r2(A, B, ls))

    def kernel(self, XA: np.ndarray, XB: np.ndarray | None = None) -> np.ndarray:
        """Signal covariance s²·m(r) between inputs in bounds units: (n, m) float64 (no noise term)."""
        A = self.to_unit(np.atleast_2d(XA))
        B = A if XB is None else self.to_unit(np.atleast_2d(XB))
        return self._kernel_unit(A, B, self.lengthscales_, self.signal_var_)

    # ------------------------------------------------------------------ Cholesky

    def _cholesky(self, K: np.ndarray) -> tuple[np.ndarray, float]:
        """Lower Cholesky factor of K (+ escalating jitter) and the absolute jitter used."""
        scale = max(float(np.add.reduce(K.diagonal()) / K.shape[0]), 1e-300)  # = the diagonal's mean
        jitter = 0.0
        rel = self.config.jitter_initial
        n = K.shape[0]
        while True:
            # LAPACK's potrf directly (what scipy.linalg.cholesky calls, without its per-call dispatch)
            L, info = _potrf(K if jitter == 0.0 else K + jitter * np.eye(n), lower=1, clean=1)
            if info == 0:
                dmin = float(L.diagonal().min()) if n else 1.0
                # numerically singular (a pivot at round-off level): treat as a failure and add jitter
                if dmin * dmin > 1e-13 * scale:
                    return L, jitter
            if rel > self.config.jitter_max:
                raise SearchError(
                    f"GP covariance is not positive definite even with jitter {jitter:.3g} "
                    f"(relative {self.config.jitter_max:g}); are the inputs finite?"
                )
            jitter = rel * scale
            rel *= 10.0

    # ------------------------------------------------------------------ likelihood

    def log_marginal_likelihood(self, log_params: np.ndarray | None = None, *, grad: bool = False,
                                include_prior: bool = False) -> float | tuple[float, np.ndarray]:
        """Log marginal likelihood of the standardised training outputs.

        Args:
            log_params: (d+2,) ``(log ℓ, log s², log σₙ²)``; the current hyperparameters if ``None``.
            grad: also return the gradient with respect to ``log_params`` ((d+2,) float64).
            include_prior: add the log-normal length-scale prior of the config (MAP objective).

        Returns:
            lml, or (lml, gradient).
        """
        if not hasattr(self, "_D2"):
            raise SearchError("GaussianProcess: call fit(X, y) before log_marginal_likelihood")
        theta = self.log_params if log_params is None else np.asarray(log_params, dtype=np.float64)
        return self._lml(theta, grad=grad, include_prior=include_prior)

    def _lml(self, theta: np.ndarray, *, grad: bool, include_prior: bool):
        """Log marginal likelihood (and gradient) of the stored data at ``theta`` (:meth:`log_marginal_likelihood`).

        The kernel's terms are computed on the upper triangle of the (symmetric) distance matrix and mirrored:
        each entry is the same floating-point expression of the same distances, so the matrices are those of the
        full computation, at half the elementwise work.
        """
        d = self.d
        inv_ls2 = np.exp(-2.0 * theta[:d])
        s2 = float(np.exp(theta[d]))
        sn2 = float(np.exp(theta[d + 1]))
        D2f, yt = self._D2f, self._yt
        n = yt.shape[0]
        up, lo = _triangle(n)
        r2 = self._D2u @ inv_ls2  # (n (n + 1) / 2,) ≥ 0: a sum of non-negative terms
        # in place where the temporaries allow; the floating-point operations are those of the formulas
        if self.config.kernel == "rbf":
            E = np.multiply(r2, -0.5, out=r2)
            Ks = np.exp(E, out=E)
            Ks *= s2
            Ks = _mirror(Ks, up, lo, n)
            dk_fac = Ks  # dk/dlogℓᵢ = k · Dᵢ²
        else:
            t = np.sqrt(r2)
            t *= _SQRT5
            e = np.negative(t)
            np.exp(e, out=e)
            t += 1.0  # u = 1 + √5 r
            Ks = np.multiply(r2, 5.0 / 3.0, out=r2)
            Ks += t
            Ks *= s2
            Ks *= e  # s² (u + 5r²/3) e^{−√5 r}
            dk_fac = np.multiply(t, s2 * (5.0 / 3.0), out=t)
            dk_fac *= e  # dk/dlogℓᵢ = fac · Dᵢ²
            Ks, dk_fac = _mirror(Ks, up, lo, n), _mirror(dk_fac, up, lo, n)
        K = Ks.copy()
        K.flat[:: n + 1] += sn2
        try:
            L, _ = self._cholesky(K)
        except SearchError:
            return (-1e25, np.zeros_like(theta)) if grad else -1e25
        alpha, _ = _potrs(L, yt, lower=1)
        lml = -0.5 * float(yt @ alpha) - float(np.sum(np.log(np.diag(L)))) - 0.5 * n * _LOG2PI
        lp, glp = 0.0, np.zeros_like(theta)
        if include_prior and self.config.lengthscale_prior is not None:
            m, s = self.config.lengthscale_prior
            z = (theta[:d] - m) / s
            lp = -0.5 * float(z @ z)
            glp[:d] = -z / s
        if not grad:
            return lml + lp
        # K⁻¹ from the factor (lower triangle only), in L's place (L is not needed after this)
        Kinv, info = scipy.linalg.lapack.dpotri(L, lower=1, overwrite_c=1)
        if info != 0:
            Kinv = scipy.linalg.cho_solve((L, True), np.eye(n), check_finite=False)
        else:  # potri fills the lower triangle; mirror it into the upper one
            np.copyto(Kinv, Kinv.T, where=_upper_mask(n))
        W = np.multiply.outer(alpha, alpha)
        W -= Kinv  # dLML/dθ = ½ tr(W dK/dθ) = ½ Σ W ∘ dK
        g = np.empty_like(theta)
        WF = W * dk_fac
        g[:d] = 0.5 * (WF.reshape(-1) @ D2f) * inv_ls2
        np.multiply(W, Ks, out=WF)
        g[d] = 0.5 * float(np.add.reduce(WF, axis=None))
        g[d + 1] = 0.5 * sn2 * float(np.trace(W))
        return lml + lp, g + glp

    # ------------------------------------------------------------------ fit / predict

    def _set_distances(self) -> None:
        """Per-dimension squared distances of the stored unit inputs: ``_D2`` (n, n, d), its (n², d) view
        ``_D2f`` and the upper triangle's rows ``_D2u`` (n (n + 1) / 2, d), which the likelihood reads."""
        n = self._U.shape[0]
        self._D2 = self._base_d2(self._U, self._U)
        self._D2f = self._D2.reshape(n * n, self.d)
        self._D2u = self._D2f[_triangle(n)[0]]

    def _set_data(self, X: np.ndarray, y: np.ndarray) -> None:
        X = np.asarray(X, dtype=np.float64)
        y = np.asarray(y, dtype=np.float64)
        if X.ndim != 2 or X.shape[1] != self.d:
            raise InputError(f"X: expected shape (n, {self.d}), found {X.shape}")
        if y.shape != (X.shape[0],):
            raise InputError(f"y: expected shape ({X.shape[0]},), found {y.shape}")
        if X.shape[0] < 1:
            raise InputError("X: expected at least one observation, found 0")
        if not (np.all(np.isfinite(X)) and np.all(np.isfinite(y))):
            raise InputError("X, y: expected finite values (drop NaN evaluations before fitting)")
        self.X_ = X.copy()
        self._U = self.to_unit(X)
        self._set_distances()
        self.y_mean_ = float(np.mean(y))
        sd = float(np.std(y))
        self.y_std_ = sd if sd > 1e-12 * max(1.0, abs(self.y_mean_)) else 1.0
        self._yt = (y - self.y_mean_) / self.y_std_
        self.y_ = y.copy()

    def _factorise(self) -> None:
        K = self.signal_var_ * self._profile(self._D2 @ self.lengthscales_**-2.0)
        K[np.diag_indices_from(K)] += self.noise_var_
        self._L, self.jitter_ = self._cholesky(K)
        self._alpha = scipy.linalg.cho_solve((self._L, True), self._yt, check_finite=False)
        self._Linv = scipy.linalg.solve_triangular(self._L, np.eye(self._L.shape[0]), lower=True, check_finite=False)
        ls = self.lengthscales_
        self._ls_lin = ls[self._idx_lin]  # the factors of _features_fitted
        self._c_per = 0.5 * self._pscale[self._idx_per] / ls[self._idx_per]
        # the training features, built by _features with its allocations: a one-row product FA @ F.T rounds
        # by F's memory alignment in OpenBLAS's kernels, so a new allocation pattern here moves single-point
        # predictions in the last bits (and every search after them)
        self._F = self._features(self._U, ls)
        self._Fn = np.sum(self._F * self._F, axis=1)
        self._LinvT = self._Linv.T
        self.lml_ = float(-0.5 * self._yt @ self._alpha - np.sum(np.log(np.diag(self._L)))
                          - 0.5 * K.shape[0] * _LOG2PI)
        self._fitted = True

    def fit(self, X: np.ndarray, y: np.ndarray, *, optimize: bool = True, rng: np.random.Generator | None = None,
            n_restarts: int | None = None) -> GaussianProcess:
        """Condition on data and (optionally) fit the hyperparameters.

        Args:
            X: (n, d) float inputs in bounds units (finite).
            y: (n,) float outputs (finite).
            optimize: maximise the (MAP) log marginal likelihood; otherwise keep the current hyperparameters.
            rng: generator for the random restarts (required when restarts > 0 and ``optimize``).
            n_restarts: overrides ``config.n_restarts`` for this call (0: warm start only).

        Returns:
            self.
        """
        self._set_data(X, y)
        if optimize:
            self._optimize(rng, self.config.n_restarts if n_restarts is None else n_restarts)
        self._factorise()
        return self

    def _optimize(self, rng: np.random.Generator | None, n_restarts: int) -> None:
        bnds = self._log_bounds()
        lo = np.array([b[0] for b in bnds])
        hi = np.array([b[1] for b in bnds])
        starts = [np.clip(self.log_params, lo, hi)]
        default = np.concatenate([np.full(self.d, np.log(0.3)), [0.0, np.log(1e-3)]])
        # the default start joins the warm start on multi-start rounds (and on the first fit) only
        if (n_restarts > 0 or not self._fitted) and not np.allclose(starts[0], default):
            starts.append(np.clip(default, lo, hi))
        if n_restarts > 0:
            if rng is None:
                raise ConfigError("GaussianProcess.fit: rng is required for random restarts (n_restarts > 0)")
            for _ in range(n_restarts):
                starts.append(rng.uniform(lo, hi))

        def f(theta: np.ndarray) -> tuple[float, np.ndarray]:
            v, g = self._lml(theta, grad=True, include_prior=True)
            return -v, -g

        best_v, best_t = np.inf, starts[0]
        for t0 in starts:
            res = scipy.optimize.minimize(f, t0, jac=True, method="L-BFGS-B", bounds=bnds,
                                          options={"maxiter": self.config.max_iter})
            if np.isfinite(res.fun) and res.fun < best_v:
                best_v, best_t = float(res.fun), res.x
        d = self.d
        self.lengthscales_ = np.exp(best_t[:d])
        self.signal_var_ = float(np.exp(best_t[d]))
        self.noise_var_ = float(np.exp(best_t[d + 1]))

    def condition(self, X: np.ndarray, y: np.ndarray) -> GaussianProcess:
        """A copy conditioned on other data with the *same* hyperparameters and output scaling (fantasies)."""
        if not self._fitted:
            raise SearchError("GaussianProcess.condition: call fit first")
        g = GaussianProcess.__new__(GaussianProcess)
        g.__dict__.update({k: v for k, v in self.__dict__.items()})
        X = np.asarray(X, dtype=np.float64)
        y = np.asarray(y, dtype=np.float64)
        g.X_, g.y_ = X.copy(), y.copy()
        g._U = g.to_unit(X)
        g._set_distances()
        g._yt = (y - self.y_mean_) / self.y_std_
        g._factorise()
        return g

    def predict_standardised(self, X: np.ndarray, *, include_noise: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """Posterior mean and standard deviation in *standardised* output units: two (m,) float64 arrays."""
        if not self._fitted:
            raise SearchError("GaussianProcess: call fit(X, y) before predict")
        X = np.atleast_2d(np.asarray(X, dtype=np.float64))
        if X.shape[1] != self.d:
            raise InputError(f"X: expected shape (m, {self.d}), found {X.shape}")
        FA = self._features_fitted((X - self._lo) / self._span)
        cross = FA @ self._F.T
        cross *= 2.0
        FA *= FA
        r2 = np.add.reduce(FA, axis=1)[:, None] + self._Fn
        r2 -= cross
        np.maximum(r2, 0.0, out=r2)
        Ks = self._profile_inplace(r2)  # (m, n)
        Ks *= self.signal_var_
        mu = Ks @ self._alpha
        V = Ks @ self._LinvT  # (m, n) = (L⁻¹ Ksᵀ)ᵀ
        var = self.signal_var_ - np.einsum("mn,mn->m", V, V)
        if include_noise:
            var += self.noise_var_
        return mu, np.sqrt(np.maximum(var, 0.0, out=var), out=var)

    def predict(self, X: np.ndarray, *, return_std: bool = True, include_noise: bool = False):
        """Posterior mean (and standard deviation) of f at X, in the units of y.

        Args:
            X: (m, d) float inputs in bounds units.
            return_std: also return the standard deviation.
            include_noise: add the noise variance (predictive distribution of a new observation).

        Returns:
            mean (m,) float64, and std (m,) float64 when ``return_std``.
        """
        mu, sd = self.predict_standardised(X, include_noise=include_noise)
        mean = mu * self.y_std_ + self.y_mean_
        return (mean, sd * self.y_std_) if return_std else mean

    def predict_cov(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Posterior mean (m,) and covariance (m, m) of f at X (y units, no noise)."""
        if not self._fitted:
            raise SearchError("GaussianProcess: call fit(X, y) before predict")
        X = np.atleast_2d(np.asarray(X, dtype=np.float64))
        Ks = self._kernel_unit(self.to_unit(X), self._U, self.lengthscales_, self.signal_var_)
        Kss = self._kernel_unit(self.to_unit(X), self.to_unit(X), self.lengthscales_, self.signal_var_)
        mu = Ks @ self._alpha * self.y_std_ + self.y_mean_
        V = scipy.linalg.solve_triangular(self._L, Ks.T, lower=True, check_finite=False)
        cov = (Kss - V.T @ V) * self.y_std_**2
        return mu, cov
