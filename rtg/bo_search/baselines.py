"""The baselines the Bayesian searches must beat: Monte-Carlo (uniform random) search and the cross-entropy
method (CEM) with a Gaussian-mixture sampling distribution."""

from __future__ import annotations

import math

import numpy as np

from rtg.bo_search.search import Search
from rtg.errors import ConfigError

__all__ = ["RandomSearch", "CEM", "fit_gmm"]

class RandomSearch(Search):
    """The slides' Monte-Carlo search: every point uniform in the bounds (no initial design), through the
    ``design_map`` when there is one."""

    name = "random"
    default_n_init = 0

    def _propose(self, q: int, U: np.ndarray, y: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        return self._design(rng.uniform(size=(q, self.d)))




# ---------------------------------------------------------------------- CEM


def fit_gmm(X: np.ndarray, k: int, rng: np.random.Generator, *, n_iter: int = 50, var_floor: float = 1e-4,
            tol: float = 1e-8) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Diagonal-covariance Gaussian mixture by EM (a small replacement for scikit-learn's GaussianMixture).

    Initialisation: k distinct data points (drawn with ``rng``) as means, the data's per-dimension variance
    as every component's variance, equal weights. Each variance is floored at ``var_floor`` (this keeps a
    component on one or two points from collapsing).

    Args:
        X: (n, d) float data, n ≥ 1.
        k: number of components (reduced to n when n < k).
        rng: generator.
        n_iter: EM iterations at most.
        var_floor: smallest variance per dimension.
        tol: stop when the mean log-likelihood improves by less.

    Returns:
        weights (k,), means (k, d), variances (k, d).
    """
    X = np.asarray(X, dtype=np.float64)
    n, d = X.shape
    k = max(1, min(k, n))
    means = X[rng.choice(n, size=k, replace=False)].copy()
    var = np.tile(np.maximum(X.var(axis=0), var_floor), (k, 1))
    w = np.full(k, 1.0 / k)
    prev = -np.inf
    for _ in range(n_iter):
        # E step (log domain)
        logp = (np.log(w)[None, :] - 0.5 * np.sum(np.log(2 * np.pi * var), axis=1)[None, :]
                - 0.5 * np.sum((X[:, None, :] - means[None]) ** 2 / var[None], axis=2))
        mx = logp.max(axis=1, keepdims=True)
        ll = float(np.mean(mx[:, 0] + np.log(np.sum(np.exp(logp - mx), axis=1))))
        R = np.exp(logp - mx)
        R /= R.sum(axis=1, keepdims=True)
        # M step
        Nk = R.sum(axis=0) + 1e-12
        w = Nk / n
        means = (R.T @ X) / Nk[:, None]
        var = np.maximum((R.T @ X**2) / Nk[:, None] - means**2, var_floor)
        if ll - prev < tol:
            break
        prev = ll
    return w, means, var


class CEM(Search):
    """Cross-entropy method (Dex-Net's CEM grasp policy, budget-limited).

    Round 0 samples ``n_init`` points (the initial design); each later round draws ``samples_per_iter``
    points from a Gaussian mixture (``n_components`` diagonal components, :func:`fit_gmm`) refitted on the
    elite — the top ``elite_frac`` of the *previous round's* finite evaluations (at least ``n_components``
    points when available). Dex-Net uses 250 initial samples, 3 rounds of 50, a 3-component GMM and the top
    25 %; the defaults here keep the elite fraction and mixture size and scale the populations to a budget
    of tens of evaluations. Samples outside the bounds are redrawn (up to 10 times, then clipped); periodic
    dimensions wrap.

    Note: ``batch_size`` is ignored: a round is one CEM population of ``samples_per_iter`` points.
    """

    name = "cem"
    default_n_init = 20

    def __init__(self, bounds: object, budget: int = 50, *, n_init: int | None = None, samples_per_iter: int = 10,
                 elite_frac: float = 0.25, n_components: int = 3, var_floor: float = 1e-4, **kwargs: object) -> None:
        if n_init is None:
            n_init = min(self.default_n_init, max(1, int(budget) // 3)) if isinstance(budget, (int, np.integer)) \
                else None
        super().__init__(bounds, budget, n_init=n_init, **kwargs)
        if samples_per_iter < 1 or not 0 < elite_frac <= 1 or n_components < 1 or not var_floor > 0:
            raise ConfigError(f"CEM: samples_per_iter >= 1, 0 < elite_frac <= 1, n_components >= 1, var_floor > 0 "
                              f"expected, found {samples_per_iter}, {elite_frac}, {n_components}, {var_floor}")
        self.samples_per_iter = int(samples_per_iter)
        self.elite_frac = float(elite_frac)
        self.n_components = int(n_components)
        self.var_floor = float(var_floor)
        self._per = np.isfinite(self.periods)

    def _reset(self, rng: np.random.Generator) -> None:
        self._last_round = 0

    def _propose(self, q: int, U: np.ndarray, y: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        q = min(self.samples_per_iter, self.budget - U.shape[0])
        # previous population = the last round's points (everything after the last proposal boundary)
        pop_u, pop_y = U[self._last_round :], y[self._last_round :]
        self._last_round = U.shape[0]
        ok = np.isfinite(pop_y)
        if ok.sum() == 0:
            return rng.uniform(size=(q, self.d))
        pu, py = pop_u[ok], pop_y[ok]
        n_elite = min(len(py), max(self.n_components, math.ceil(self.elite_frac * len(py))))
        elite = pu[np.argsort(-py, kind="stable")[:n_elite]]
        w, mu, var = fit_gmm(elite, self.n_components, rng, var_floor=self.var_floor)
        comp = rng.choice(len(w), size=q, p=w / w.sum())
        sd = np.sqrt(var[comp])
        S = mu[comp] + sd * rng.standard_normal((q, self.d))
        for _ in range(10):
            bad = np.any(((S < 0) | (S > 1)) & ~self._per, axis=1)
            if not bad.any():
                break
            S[bad] = mu[comp[bad]] + sd[bad] * rng.standard_normal((int(bad.sum()), self.d))
        if self._per.any():  # wrap periodic dimensions by their period (unit-cube units)
            p = (self.periods / self._span)[self._per]
            S[:, self._per] = np.mod(S[:, self._per], p)
        return np.clip(S, 0.0, 1.0)
