"""Inner maximisation of an acquisition over the unit cube: DIRECT, then a local polish.

1. ``scipy.optimize.direct`` (locally biased DIRECT-L) with an explicit ``maxfun`` and ``len_tol``; every
   point it evaluates is kept.
2. A vectorised pass over extra starts: random points and caller-given candidates (e.g. the best
   observations so far).
3. A local polish of the best few distinct points of 1–2 (``InnerConfig.polish``):

   * ``"lbfgsb"``: L-BFGS-B from each start in turn, with central-difference gradients computed in one batched
     call of the acquisition per gradient;
   * ``"joint"``: one L-BFGS-B run over all starts at once as one separable problem in ``n_polish · d``
     variables (the sum of the negated acquisitions; BoTorch's multi-start scheme), so each evaluation is one
     batched call for every start; the line search is then shared, and a start can stop short of where it
     would have gone alone;
   * ``"newton"``: every start in lockstep, each with its own step: per iteration one batched call gives the
     value, the central-difference gradient and Hessian of every start, a modified Newton direction (the
     Hessian's eigenvalues made negative, at least ``newton_min_curvature`` in size, so the direction always
     ascends; coordinates held at a face the gradient points out of), and a second batched call tries the
     step lengths 1, ½, …, ``2^-(newton_steps-1)`` projected onto the cube, keeping each start's best if it
     improves. SciPy has no multi-start bound-constrained minimiser that keeps the starts' line searches
     apart; for a cheap acquisition in a few dimensions the time of ``"lbfgsb"`` is mostly the per-call
     overhead of one small call after another, which this avoids.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import scipy.optimize

from rtg.errors import ConfigError

__all__ = ["InnerConfig", "maximize_acquisition", "newton_polish", "POLISHES"]

#: The local polishes of :class:`InnerConfig` (module docstring).
POLISHES = ("lbfgsb", "joint", "newton")


@dataclass(frozen=True)
class InnerConfig:
    """Settings of :func:`maximize_acquisition`.

    Attributes:
        direct_maxfun: DIRECT's evaluation budget per dimension (``maxfun = direct_maxfun · d``).
        direct_len_tol: DIRECT's ``len_tol`` (stop when the best hyper-rectangle is this small).
        n_random: random starts evaluated in one batch.
        n_polish: number of best distinct points polished.
        polish_maxiter: iterations per polish (L-BFGS-B's ``maxiter``, or Newton iterations).
        fd_step: central-difference step for the polish gradient (unit-cube units).
        polish: ``"lbfgsb"`` (one L-BFGS-B run per start), ``"joint"`` (one L-BFGS-B run over the stacked
            starts) or ``"newton"`` (batched modified Newton, every start in lockstep); module docstring.
        newton_fd_step: central-difference step of the Newton polish's gradient and Hessian (unit-cube units;
            larger than ``fd_step``, as second differences lose precision as ``ε / h²``).
        newton_steps: step lengths tried per Newton iteration (1, ½, …).
        newton_min_curvature: smallest |eigenvalue| of the Newton polish's modified Hessian (acquisition units
            per unit-cube length²): caps the step where the acquisition is nearly flat.
    """

    direct_maxfun: int = 50
    direct_len_tol: float = 1e-3
    n_random: int = 256
    n_polish: int = 3
    polish_maxiter: int = 30
    fd_step: float = 1e-5
    polish: str = "lbfgsb"
    newton_fd_step: float = 1e-4
    newton_steps: int = 6
    newton_min_curvature: float = 1e-3

    def __post_init__(self) -> None:
        if self.direct_maxfun < 0 or self.n_random < 0 or self.n_polish < 0 or self.polish_maxiter < 1:
            raise ConfigError(f"InnerConfig: non-negative counts expected, found {self}")
        if self.direct_maxfun == 0 and self.n_random == 0:
            raise ConfigError("InnerConfig: direct_maxfun and n_random cannot both be 0")
        if not 0 < self.direct_len_tol < 1 or not 0 < self.fd_step < 0.1:
            raise ConfigError(f"InnerConfig: 0 < direct_len_tol < 1 and 0 < fd_step < 0.1 expected, found {self}")
        if self.polish not in POLISHES:
            raise ConfigError(f"InnerConfig.polish: expected one of {', '.join(POLISHES)}, found {self.polish!r}")
        if not (0 < self.newton_fd_step < 0.1 and self.newton_steps >= 1 and self.newton_min_curvature > 0):
            raise ConfigError(f"InnerConfig: 0 < newton_fd_step < 0.1, newton_steps >= 1 and newton_min_curvature "
                              f"> 0 expected, found {self.newton_fd_step}, {self.newton_steps}, "
                              f"{self.newton_min_curvature}")


def maximize_acquisition(acq: Callable[[np.ndarray], np.ndarray], d: int, rng: np.random.Generator, *,
                         config: InnerConfig | None = None, candidates: np.ndarray | None = None
                         ) -> tuple[np.ndarray, float]:
    """Maximise a batched acquisition over ``[0, 1]^d``.

    Args:
        acq: ``acq(U (m, d)) -> (m,)`` in unit-cube coordinates, larger is better.
        d: dimension.
        rng: generator for the random starts.
        config: :class:`InnerConfig`.
        candidates: (k, d) extra starting points in the unit cube.

    Returns:
        (u_best (d,) float64 in [0, 1]^d, acquisition value).
    """
    cfg = config or InnerConfig()
    pts: list[np.ndarray] = []
    vals: list[np.ndarray] = []
    if cfg.direct_maxfun > 0:
        hist_x: list[np.ndarray] = []
        hist_v: list[float] = []

        def f(u: np.ndarray) -> float:
            v = float(acq(u[None, :])[0])
            hist_x.append(np.array(u, dtype=np.float64))
            hist_v.append(v)
            return -v

        scipy.optimize.direct(f, [(0.0, 1.0)] * d, maxfun=cfg.direct_maxfun * d, maxiter=10_000,
                              len_tol=cfg.direct_len_tol, locally_biased=True)
        pts.append(np.array(hist_x))
        vals.append(np.array(hist_v))
    extra = [rng.uniform(size=(cfg.n_random, d))] if cfg.n_random else []
    if candidates is not None and len(candidates):
        extra.append(np.clip(np.asarray(candidates, dtype=np.float64).reshape(-1, d), 0.0, 1.0))
    if extra:
        E = np.vstack(extra)
        pts.append(E)
        vals.append(np.asarray(acq(E), dtype=np.float64))
    P = np.vstack(pts)
    V = np.concatenate(vals)
    V = np.where(np.isfinite(V), V, -np.inf)
    order = np.argsort(-V, kind="stable")
    best_u, best_v = P[order[0]].copy(), float(V[order[0]])
    starts: list[np.ndarray] = []
    for i in order:
        if len(starts) >= cfg.n_polish:
            break
        if all(np.max(np.abs(P[i] - s)) > 1e-3 for s in starts):
            starts.append(P[i])
    h = cfg.fd_step
    eye = np.eye(d)

    def neg(x: np.ndarray) -> tuple[float, np.ndarray]:
        # k = x.size / d stacked points and their 2d central-difference neighbours (one-sided at the box faces)
        # in one batch of k (1 + 2d) points: minus the sum of their acquisitions and its gradient (k d,)
        U = x.reshape(-1, d)
        k = U.shape[0]
        up = np.minimum(U[:, None, :] + h * eye, 1.0)  # (k, d, d): point i moved up along axis j
        dn = np.maximum(U[:, None, :] - h * eye, 0.0)
        v = np.asarray(acq(np.vstack([U, up.reshape(-1, d), dn.reshape(-1, d)])), dtype=np.float64)
        step = np.maximum(np.diagonal(up - dn, axis1=1, axis2=2), 1e-300)  # (k, d)
        g = (v[k : k + k * d] - v[k + k * d :]).reshape(k, d) / step
        return -float(np.sum(v[:k])), -g.ravel()

    if cfg.polish == "newton" and starts:
        ends, v = newton_polish(acq, np.array(starts), maxiter=cfg.polish_maxiter, h=cfg.newton_fd_step,
                                n_steps=cfg.newton_steps, min_curvature=cfg.newton_min_curvature)
        i = int(np.argmax(v))
        if v[i] > best_v:
            best_u, best_v = ends[i].copy(), float(v[i])
        return best_u, best_v
    if cfg.polish == "joint" and len(starts) > 1:
        k = len(starts)
        res = scipy.optimize.minimize(neg, np.ravel(starts), jac=True, method="L-BFGS-B",
                                      bounds=[(0.0, 1.0)] * (k * d), options={"maxiter": cfg.polish_maxiter})
        ends = np.clip(res.x.reshape(k, d), 0.0, 1.0)
        v = np.asarray(acq(ends), dtype=np.float64)
        v = np.where(np.isfinite(v), v, -np.inf)
        i = int(np.argmax(v))
        if v[i] > best_v:
            best_u, best_v = ends[i].copy(), float(v[i])
        return best_u, best_v
    for s in starts:
        res = scipy.optimize.minimize(neg, s, jac=True, method="L-BFGS-B", bounds=[(0.0, 1.0)] * d,
                                      options={"maxiter": cfg.polish_maxiter})
        v = -float(res.fun)
        if np.isfinite(v) and v > best_v:
            best_u, best_v = np.clip(res.x, 0.0, 1.0), v
    return best_u, best_v


def _stencil_offsets(d: int, h: float) -> np.ndarray:
    """Central-difference stencil offsets (1 + 2d + 2d(d − 1), d): ``[0, ± h e_i, ± h e_i ± h e_j (i < j)]``
    in the order ``0, +e_i, −e_i, (+,+), (+,−), (−,+), (−,−)``."""
    eye = h * np.eye(d)
    parts = [np.zeros((1, d)), eye, -eye]
    i, j = np.triu_indices(d, 1)
    for si, sj in ((1, 1), (1, -1), (-1, 1), (-1, -1)):
        parts.append(si * eye[i] + sj * eye[j])
    return np.vstack(parts)


def newton_polish(acq: Callable[[np.ndarray], np.ndarray], starts: np.ndarray, *, maxiter: int = 10,
                  h: float = 1e-4, n_steps: int = 6, min_curvature: float = 1e-3, tol: float = 1e-9,
                  ) -> tuple[np.ndarray, np.ndarray]:
    """Batched modified-Newton ascent of ``acq`` from every start at once, inside ``[0, 1]^d``.

    Each iteration makes two batched calls of ``acq``: the central-difference value, gradient and Hessian of
    every start (``1 + 2d²`` points each), then ``n_steps`` step lengths (1, ½, …) along each start's direction
    ``−V diag(1 / λ') Vᵀ g``, where ``H = V diag(λ) Vᵀ`` and ``λ' = −max(|λ|, c)`` (so the direction ascends;
    coordinates at a face whose gradient points outward are held there, as in Bertsekas' projected Newton
    method), projected onto the cube. A start moves to its best trial point if that beats its value by more
    than ``tol · (1 + |value|)``, and stops when none does. No start's value ever decreases.

    Args:
        acq: ``acq(U (m, d)) -> (m,)``, larger is better.
        starts: (k, d) points in the unit cube.
        maxiter: Newton iterations at most.
        h: difference step (unit-cube units); the stencil's centre is kept ``h`` inside the faces.
        n_steps: step lengths tried per iteration.
        min_curvature: ``c`` above.
        tol: relative improvement below which a start stops.

    Returns:
        (k, d) end points and their (k,) acquisition values (−inf where not finite).
    """
    X = np.clip(np.asarray(starts, dtype=np.float64), 0.0, 1.0)
    k, d = X.shape
    offsets = _stencil_offsets(d, h)
    m = offsets.shape[0]
    val = np.asarray(acq(X), dtype=np.float64)
    val = np.where(np.isfinite(val), val, -np.inf)
    active = np.ones(k, dtype=bool)
    alphas = 0.5 ** np.arange(n_steps)
    i, j = np.triu_indices(d, 1)
    ar = np.arange(d)
    for _ in range(maxiter):
        idx = np.nonzero(active)[0]
        if not idx.size:
            break
        C = np.clip(X[idx], h, 1.0 - h)  # the stencil stays inside the cube
        f = np.asarray(acq((C[:, None, :] + offsets).reshape(-1, d)), dtype=np.float64).reshape(idx.size, m)
        if not np.all(np.isfinite(f)):
            bad = ~np.all(np.isfinite(f), axis=1)
            active[idx[bad]] = False
            idx, C, f = idx[~bad], C[~bad], f[~bad]
            if not idx.size:
                break
        f0, fp, fm = f[:, 0], f[:, 1 : 1 + d], f[:, 1 + d : 1 + 2 * d]
        g = (fp - fm) / (2 * h)
        Hs = np.empty((idx.size, d, d))  # every entry is set below
        Hs[:, ar, ar] = (fp - 2 * f0[:, None] + fm) / h**2
        if i.size:
            n = i.size
            q = f[:, 1 + 2 * d :].reshape(idx.size, 4, n)
            hij = (q[:, 0] - q[:, 1] - q[:, 2] + q[:, 3]) / (4 * h * h)
            Hs[:, i, j] = hij
            Hs[:, j, i] = hij
        # coordinates at a face whose gradient points out of the cube stay there (projected Newton, Bertsekas
        # 1982): their rows and columns leave the Newton system, so the step cannot be undone by the projection
        Xi = X[idx]
        held = ((Xi <= 2 * h) & (g < 0)) | ((Xi >= 1 - 2 * h) & (g > 0))
        if held.any():
            free = ~held
            Hs = np.where(free[:, :, None] & free[:, None, :], Hs, 0.0)
            Hs[:, ar, ar] = np.where(free, Hs[:, ar, ar], -1.0)
            g = np.where(free, g, 0.0)
        lam, V = np.linalg.eigh(Hs)
        lam = -np.maximum(np.abs(lam), min_curvature)  # negative definite: an ascent direction
        step = -np.einsum("kij,kj->ki", V, np.einsum("kji,kj->ki", V, g) / lam)
        T = np.clip(Xi[:, None, :] + alphas[None, :, None] * step[:, None, :], 0.0, 1.0)  # (k', s, d)
        tv = np.asarray(acq(T.reshape(-1, d)), dtype=np.float64).reshape(idx.size, n_steps)
        tv = np.where(np.isfinite(tv), tv, -np.inf)
        b = np.argmax(tv, axis=1)
        best = tv[np.arange(idx.size), b]
        better = best > val[idx] + tol * (1.0 + np.abs(val[idx]))
        X[idx[better]] = T[np.arange(idx.size), b][better]
        val[idx[better]] = best[better]
        active[idx[~better]] = False
    return X, val
