"""Inner maximisation of an acquisition over the unit cube: DIRECT, then L-BFGS-B polish.

1. ``scipy.optimize.direct`` (locally biased DIRECT-L) with an explicit ``maxfun`` and ``len_tol``; every
   point it evaluates is kept.
2. A vectorised pass over extra starts: random points and caller-given candidates (e.g. the best
   observations so far).
3. L-BFGS-B from the best few distinct points of 1–2, with central-difference gradients computed in one
   batched call of the acquisition per gradient: one start after the other, or (``joint_polish``) all starts
   at once as one separable problem in ``n_polish · d`` variables (the sum of the negated acquisitions), so
   that each L-BFGS-B evaluation is one batched call for every start — fewer, larger calls, which is where
   the time goes for a cheap acquisition; the line search is then shared, so a start can stop a little short
   of where it would have gone alone.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import scipy.optimize

from rtg.errors import ConfigError

__all__ = ["InnerConfig", "maximize_acquisition"]


@dataclass(frozen=True)
class InnerConfig:
    """Settings of :func:`maximize_acquisition`.

    Attributes:
        direct_maxfun: DIRECT's evaluation budget per dimension (``maxfun = direct_maxfun · d``).
        direct_len_tol: DIRECT's ``len_tol`` (stop when the best hyper-rectangle is this small).
        n_random: random starts evaluated in one batch.
        n_polish: number of best distinct points polished by L-BFGS-B.
        polish_maxiter: L-BFGS-B iterations per polish.
        fd_step: central-difference step for the polish gradient (unit-cube units).
        joint_polish: polish every start in one L-BFGS-B run over the stacked points (module docstring)
            instead of one run per start.
    """

    direct_maxfun: int = 50
    direct_len_tol: float = 1e-3
    n_random: int = 256
    n_polish: int = 3
    polish_maxiter: int = 30
    fd_step: float = 1e-5
    joint_polish: bool = False

    def __post_init__(self) -> None:
        if self.direct_maxfun < 0 or self.n_random < 0 or self.n_polish < 0 or self.polish_maxiter < 1:
            raise ConfigError(f"InnerConfig: non-negative counts expected, found {self}")
        if self.direct_maxfun == 0 and self.n_random == 0:
            raise ConfigError("InnerConfig: direct_maxfun and n_random cannot both be 0")
        if not 0 < self.direct_len_tol < 1 or not 0 < self.fd_step < 0.1:
            raise ConfigError(f"InnerConfig: 0 < direct_len_tol < 1 and 0 < fd_step < 0.1 expected, found {self}")
        if not isinstance(self.joint_polish, bool):
            raise ConfigError(f"InnerConfig.joint_polish: expected a bool, found {self.joint_polish!r}")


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

    if cfg.joint_polish and len(starts) > 1:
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
