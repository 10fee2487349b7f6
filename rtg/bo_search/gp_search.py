"""The model-based searches: GP-UCB and expected improvement (:class:`rtg.bo_search.search.Search` methods).

* Both work in the unit cube: the GP is refitted (warm-started L-BFGS-B, multi-start every ``refit_every``
  rounds) before each round, the acquisition is maximised by DIRECT + L-BFGS-B (:mod:`rtg.bo_search.optimize`),
  and a batch of q > 1 is filled by the *kriging believer* heuristic (the GP is conditioned on its own mean at
  each chosen point).
* While the finite observations carry no ranking (none, or all equal: e.g. every early grasp missed and
  scored the same floor), the acquisition is degenerate — the posterior mean is flat and EI / UCB only follow
  σ, which a stationary GP makes largest at the corners of the box (the "boundary over-exploration" of
  Siivola et al. 2018). ``uninformed="acquisition"`` (default) keeps the plain acquisition (and a uniform
  point while fewer than two observations are finite); ``"imse"`` picks the point that most reduces the
  integrated posterior variance over the box (:func:`imse_points`, the ALC / IMSE design of Cohn 1996,
  Sacks et al. 1989). On the grasp benchmark ``"imse"`` was slower on the glass and missed the mug (see
  ``bench/HISTORY.md``, "Filling the box while every trial is a miss"): the acquisition's corner trials are misses
  too, but once the corners are taken the most uncertain point left is the centre of the box, where those
  objects' good grasps lie.
* :class:`ExpectedImprovement` with ``failure_below`` is constrained EI: EI × P(success) from a second GP on
  the success/failure labels (misses and collisions of a grasp score a known floor).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import scipy.optimize
from scipy.special import ndtr
from scipy.stats import norm, qmc, rankdata, yeojohnson

from rtg.bo_search.acquisition import expected_improvement, srinivas_beta, ucb
from rtg.bo_search.gp import GaussianProcess, GPConfig
from rtg.bo_search.optimize import InnerConfig, maximize_acquisition
from rtg.bo_search.search import Search
from rtg.errors import ConfigError

__all__ = ["GPUCB", "ExpectedImprovement", "imse_points", "warp_outputs", "yeojohnson_mle", "WARPS", "UNINFORMED"]

WARPS = ("none", "rank", "power")
UNINFORMED = ("acquisition", "imse")


def warp_outputs(y: np.ndarray, kind: str) -> np.ndarray:
    """Monotone output warping applied before the GP fit: (n,) -> (n,) float64.

    * ``"none"``: y unchanged (the GP standardises it).
    * ``"rank"``: the Gaussian copula ``Φ⁻¹((rank − ½) / n)`` with tied values sharing their mean rank
      (Salinas et al. 2020). It keeps the order of the observations and nothing else, so a deep floor
      (misses, collisions, points outside a mask) or a heavy tail cannot flatten the structure near the top.
      The incumbent is unchanged (a monotone map keeps the argmax); acquisitions work on the warped scale.
    * ``"power"``: the Yeo–Johnson power transform of the standardised values with its maximum-likelihood
      exponent (``scipy.stats.yeojohnson``; HEBO's output warping, Cowen-Rivers et al. 2022). Monotone and
      smooth: it removes the skew of a long tail (the far-below-optimum values of Branin or Rosenbrock)
      while keeping the order *and* the spacing near the top, which rank warping flattens.
    """
    y = np.asarray(y, dtype=np.float64)
    if kind == "none":
        return y
    if kind == "rank":
        return norm.ppf((rankdata(y, method="average") - 0.5) / y.size)
    if kind == "power":
        sd = float(np.std(y))
        if y.size < 3 or not sd > 0:
            return y
        z = (y - np.mean(y)) / sd
        with np.errstate(all="ignore"):
            w = yeojohnson(z, lmbda=yeojohnson_mle(z))
        return w if np.all(np.isfinite(w)) and np.ptp(w) > 0 else z
    raise ConfigError(f"warp: expected one of {WARPS}, found {kind!r}")

def _yeojohnson_transform(x: np.ndarray, lam: float) -> np.ndarray:
    """The Yeo–Johnson transform of x (n,) with exponent ``lam``, with the same floating-point operations as
    SciPy's (``expm1`` / ``log1p`` forms, the λ = 0 and λ = 2 branches within machine epsilon)."""
    eps = np.finfo(np.float64).eps
    out = np.zeros_like(x, dtype=np.float64)
    pos = x >= 0
    if abs(lam) < eps:
        out[pos] = np.log1p(x[pos])
    else:
        out[pos] = np.expm1(lam * np.log1p(x[pos])) / lam
    if abs(lam - 2) > eps:
        out[~pos] = -np.expm1((2 - lam) * np.log1p(-x[~pos])) / (2 - lam)
    else:
        out[~pos] = -np.log1p(-x[~pos])
    return out


def yeojohnson_mle(x: np.ndarray) -> float:
    """Maximum-likelihood Yeo–Johnson exponent of finite x (n,): the value ``scipy.stats.yeojohnson_normmax``
    returns, found the same way (bounded Brent search, ``fminbound``, over the exponent range that keeps the
    transform of up to 20 × max |x| finite, xtol 1.48e-8) on the same log-likelihood
    ``−n/2 · log var(ψ_λ(x)) + (λ − 1) Σ sign(x) log1p(|x|)``, evaluated here without SciPy's per-call array-API
    dispatch (about 25× faster at n = 50; the equality is tested).
    """
    x = np.asarray(x, dtype=np.float64)
    if not np.all(np.isfinite(x)):
        raise ConfigError("yeojohnson_mle: the input must be finite")
    if np.all(x == 0):
        return 1.0
    n = x.size
    s = float(np.sum(np.sign(x) * np.log1p(np.abs(x))))
    tiny = np.finfo(np.float64).smallest_normal

    def neg_llf(lam: float) -> float:
        var = np.var(_yeojohnson_transform(x, lam))
        log_sigma = np.log(var) if var >= tiny else -np.inf
        llf = -n / 2 * log_sigma + (lam - 1) * s
        return np.inf if np.isinf(llf) else -llf

    finfo = np.finfo(np.float64)
    log1p_max_x = np.log1p(20 * np.max(np.abs(x)))
    log_eps = np.log(finfo.eps)
    lb = (np.log(finfo.tiny) - log_eps) / 2 / log1p_max_x
    ub = (np.log(finfo.max) + log_eps) / 2 / log1p_max_x
    if np.all(x < 0):
        lb, ub = 2 - ub, 2 - lb
    elif np.any(x < 0):
        lb, ub = max(2 - ub, lb), min(2 - lb, ub)
    return float(scipy.optimize.fminbound(neg_llf, lb, ub, xtol=1.48e-08))


def imse_points(q: int, done: np.ndarray, rng: np.random.Generator, *, periods: np.ndarray | None = None,
                lengthscale: float = 0.3, noise: float = 1e-6, n_ref: int = 1024,
                kernel: str = "matern52") -> np.ndarray:
    """q points of the unit cube that most reduce the integrated posterior variance (greedy IMSE / ALC design).

    A GP prior with fixed hyperparameters (unit signal variance, isotropic ``lengthscale`` in unit-cube units,
    relative ``noise``) is conditioned on the points already evaluated (their values do not enter a posterior
    variance). Each new point maximises ``Σ_r cov(r, c)² / (var(c) + noise)`` — the drop of the posterior
    variance summed over a scrambled-Sobol reference set r of ``n_ref`` points, which is also the candidate
    set c — and is then added to the conditioning set. Unlike maximum variance, which a stationary kernel puts
    in the corners, the criterion favours points whose neighbourhood lies inside the box.

    Args:
        q: number of points (≥ 1).
        done: (n, d) unit-cube points already evaluated (n may be 0).
        rng: generator (seeds the reference set).
        periods: (d,) periods in unit-cube units (NaN = not periodic), or None.
        lengthscale: prior length scale (unit-cube units).
        noise: noise variance relative to the signal variance.
        n_ref: reference / candidate points (rounded up to a power of two).
        kernel: ``"matern52"`` or ``"rbf"``.

    Returns:
        (q, d) float64 in [0, 1]^d.
    """
    done = np.atleast_2d(np.asarray(done, dtype=np.float64))
    d = done.shape[1]
    if q < 1 or not lengthscale > 0 or not noise > 0 or n_ref < 2:
        raise ConfigError(f"imse_points: q >= 1, lengthscale > 0, noise > 0, n_ref >= 2 expected, found {q}, "
                          f"{lengthscale}, {noise}, {n_ref}")
    gp = GaussianProcess(np.array([[0.0, 1.0]] * d), periodic=periods, config=GPConfig(kernel=kernel))
    ls = np.full(d, float(lengthscale))
    R = qmc.Sobol(d, scramble=True, seed=int(rng.integers(2**63 - 1))).random_base2(math.ceil(math.log2(n_ref)))
    C0 = gp._kernel_unit(R, R, ls, 1.0)  # prior covariance (m, m) between reference points
    P = done
    out = []
    for _ in range(q):
        C = C0
        if P.shape[0]:
            Kp = gp._kernel_unit(P, P, ls, 1.0) + noise * np.eye(P.shape[0])
            Krp = gp._kernel_unit(R, P, ls, 1.0)
            L = np.linalg.cholesky(Kp + 1e-10 * np.eye(P.shape[0]))
            V = np.linalg.solve(L, Krp.T)  # (n, m)
            C = C - V.T @ V
        score = np.sum(C * C, axis=0) / (np.diag(C) + noise)
        u = R[int(np.argmax(score))]
        out.append(u)
        P = np.vstack([P, u])
    return np.array(out)


class _GPSearch(Search):
    """Shared GP-based loop: fit the GP on the finite history, maximise ``_acquisition`` (kriging believer).

    The initial design has ``n_init`` points, by default 2 (d + 1) (:meth:`_default_n_init`).
    """

    def __init__(self, bounds: object, budget: int = 50, *, n_init: int | None = None, batch_size: int = 1,
                 periodic: object = None, init: str = "sobol", gp_config: GPConfig | None = None,
                 inner: InnerConfig | None = None, refit_every: int = 5, n_candidates: int = 3,
                 warp: str = "power", uninformed: str = "acquisition",
                 design_map: Callable[[np.ndarray], np.ndarray] | None = None) -> None:
        super().__init__(bounds, budget, n_init=n_init, batch_size=batch_size, periodic=periodic, init=init,
                         design_map=design_map)
        if warp not in WARPS:
            raise ConfigError(f"warp: expected one of {WARPS}, found {warp!r}")
        if uninformed not in UNINFORMED:
            raise ConfigError(f"uninformed: expected one of {UNINFORMED}, found {uninformed!r}")
        self.warp = warp
        self.uninformed = uninformed
        self.gp_config = gp_config or GPConfig()
        self.inner = inner or InnerConfig()
        if refit_every < 1 or n_candidates < 0:
            raise ConfigError(f"refit_every >= 1 and n_candidates >= 0 expected, found {refit_every}, {n_candidates}")
        self.refit_every = int(refit_every)
        self.n_candidates = int(n_candidates)
        # the GP works on the unit cube; periods are rescaled accordingly
        self._unit_periods = np.where(np.isfinite(self.periods), self.periods / self._span, np.nan)

    def _default_n_init(self) -> int:
        """2 (d + 1) points (BoTorch's tutorials' initial design): with 5 in every dimension, about half of the
        Hartmann-6 runs spent their whole budget in the second-best basin (``BENCHMARKS.md``, "Search on standard
        test functions")."""
        return 2 * (self.d + 1)

    def _reset(self, rng: np.random.Generator) -> None:
        self._gp = GaussianProcess(np.array([[0.0, 1.0]] * self.d), periodic=self._unit_periods,
                                   config=self.gp_config)
        self._round = 0

    def _acquisition(self, gp: GaussianProcess, y_best_std: float, t: int) -> Callable[[np.ndarray], np.ndarray]:
        raise NotImplementedError

    def _propose(self, q: int, U: np.ndarray, y: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        ok = np.isfinite(y)
        if self.uninformed == "imse" and (not ok.any() or np.ptp(y[ok]) == 0.0):
            # no ranking information yet: fill the box (every evaluated point counts, NaN ones included)
            prior = self.gp_config.lengthscale_prior
            ls = float(np.exp(prior[0])) if prior is not None else 0.3
            return imse_points(q, U, rng, periods=self._unit_periods, lengthscale=ls, kernel=self.gp_config.kernel)
        if ok.sum() < 2:
            return rng.uniform(size=(q, self.d))
        Uf, yf = U[ok], warp_outputs(y[ok], self.warp)
        restarts = self.gp_config.n_restarts if self._round % self.refit_every == 0 else 0
        self._round += 1
        gp = self._gp.fit(Uf, yf, rng=rng, n_restarts=restarts)
        out = []
        Ub, yb = Uf, yf
        for _ in range(q):
            yt = (yb - gp.y_mean_) / gp.y_std_
            cand = Ub[np.argsort(-yt, kind="stable")[: self.n_candidates]]
            acq = self._acquisition(gp, float(np.max(yt)), U.shape[0] + len(out) + 1)
            u, _ = maximize_acquisition(acq, self.d, rng, config=self.inner, candidates=cand)
            out.append(u)
            if len(out) < q:  # kriging believer: condition on the posterior mean at u
                mu = gp.predict(u[None, :], return_std=False)
                Ub, yb = np.vstack([Ub, u]), np.concatenate([yb, mu])
                gp = gp.condition(Ub, yb)
        return np.array(out)


class GPUCB(_GPSearch):
    """GP-UCB: maximise ``μ + √β σ`` (standardised GP outputs; see :mod:`rtg.bo_search.acquisition`).

    Args:
        beta: a fixed β ≥ 0, or ``"srinivas"`` for the schedule :func:`~rtg.bo_search.acquisition.srinivas_beta`
            (t = number of the evaluation being chosen; δ = 0.1).
        beta_scale: multiplier of the Srinivas schedule (default 0.05: √β ≈ 1.3–1.4 for d = 2 over 40
            evaluations, ≈ 2 for d = 6 at 120; the 0.2 of Srinivas et al.'s experiments explored the box
            faces at budgets of 10–20 · d, see ``BENCHMARKS.md``, "Search on standard test functions").
        Other arguments: see :class:`Search` and ``_GPSearch`` (gp_config, inner, refit_every, n_candidates,
            warp: output warping before the fit, :func:`warp_outputs` (default ``"power"``); uninformed:
            ``"imse"`` | ``"acquisition"``,
            the rule while the finite observations are all equal or absent (module docstring)).
    """

    name = "ucb"

    def __init__(self, bounds: object, budget: int = 50, *, beta: float | str = "srinivas", beta_scale: float = 0.05,
                 **kwargs: object) -> None:
        super().__init__(bounds, budget, **kwargs)
        if isinstance(beta, str):
            if beta != "srinivas":
                raise ConfigError(f"beta: expected a number >= 0 or 'srinivas', found {beta!r}")
        elif not beta >= 0:
            raise ConfigError(f"beta: expected a number >= 0 or 'srinivas', found {beta!r}")
        if not beta_scale > 0:
            raise ConfigError(f"beta_scale: expected > 0, found {beta_scale!r}")
        self.beta = beta
        self.beta_scale = float(beta_scale)

    def beta_at(self, t: int) -> float:
        """β used to choose evaluation number t (1-based)."""
        if isinstance(self.beta, str):
            return srinivas_beta(t, self.d, scale=self.beta_scale)
        return float(self.beta)

    def _acquisition(self, gp: GaussianProcess, y_best_std: float, t: int) -> Callable[[np.ndarray], np.ndarray]:
        beta = self.beta_at(t)

        def a(Uq: np.ndarray) -> np.ndarray:
            mu, sd = gp.predict_standardised(Uq)
            return ucb(mu, sd, beta)

        return a


class ExpectedImprovement(_GPSearch):
    """Expected improvement with exploration margin ξ (standardised output units; Lizotte 2008), as the seed paper.

    With ``failure_below`` set, an evaluation ``y <= failure_below`` is a *failure* (e.g. a grasp whose jaws
    miss or whose open hand collides, scored at a known floor) and EI is weighted by the probability of
    success (constrained EI, Gelbart, Snoek & Adams 2014): a second GP is regressed on the labels
    (+1 success, −1 failure; same kernel family and periods, own hyperparameters) and
    ``P(success | x) = Φ(μ_c(x) / √(1 + σ_c²(x)))`` (the probit predictive of a latent GP). The objective GP
    still sees every finite value (failures included), so the signed quality keeps leading the search.
    The weighting applies once both labels have been observed. ``label_fit="every"`` (default) refits the
    label GP's hyperparameters every round like the objective GP's; ``"multistart"`` refits them only on the
    multi-start rounds and conditions in between (cheaper, but worse on the mug benchmark; see
    ``bench/HISTORY.md``, "Label GP refits").

    Args:
        xi: ξ ≥ 0, in units of the standard deviation of the observed outputs (default 0, BoTorch's choice
            too: any ξ > 0 caps the precision EI seeks at ξ · std(y), which for a function with a long tail
            of poor values, whose std is large, stops the refinement of the incumbent).
        failure_below: threshold at or below which an evaluation counts as a failure, or ``None`` (plain EI).
        label_fit: ``"every"`` or ``"multistart"``, when the label GP's hyperparameters are refitted.
        Other arguments: see :class:`GPUCB`.
    """

    name = "ei"

    def __init__(self, bounds: object, budget: int = 50, *, xi: float = 0.0, failure_below: float | None = None,
                 label_fit: str = "every", **kwargs: object) -> None:
        super().__init__(bounds, budget, **kwargs)
        if label_fit not in ("every", "multistart"):
            raise ConfigError(f"label_fit: expected 'every' or 'multistart', found {label_fit!r}")
        self.label_fit = label_fit
        if not xi >= 0:
            raise ConfigError(f"xi: expected >= 0, found {xi!r}")
        self.xi = float(xi)
        if failure_below is not None and not np.isfinite(failure_below):
            raise ConfigError(f"failure_below: expected a finite number or None, found {failure_below!r}")
        self.failure_below = None if failure_below is None else float(failure_below)

    def _reset(self, rng: np.random.Generator) -> None:
        super()._reset(rng)
        self._gpc = GaussianProcess(np.array([[0.0, 1.0]] * self.d), periodic=self._unit_periods,
                                    config=self.gp_config)
        self._pfeas: Callable[[np.ndarray], np.ndarray] | None = None
        self._gpc_fitted = False

    def _propose(self, q: int, U: np.ndarray, y: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        self._pfeas = None
        if self.failure_below is not None:
            ok = np.isfinite(y)
            lab = np.where(y[ok] <= self.failure_below, -1.0, 1.0)
            if ok.sum() >= 2 and np.unique(lab).size == 2:
                restarts = self.gp_config.n_restarts if self._round % self.refit_every == 0 else 0
                if self.label_fit == "every" or restarts or not self._gpc_fitted:
                    gpc = self._gpc.fit(U[ok], lab, rng=rng, n_restarts=restarts)
                    self._gpc_fitted = True
                else:  # "multistart": between multi-start refits keep the hyperparameters, condition only
                    gpc = self._gpc.condition(U[ok], lab)

                def pfeas(Uq: np.ndarray) -> np.ndarray:
                    mu, sd = gpc.predict(Uq)
                    return ndtr(mu / np.sqrt(1.0 + sd * sd))

                self._pfeas = pfeas
        return super()._propose(q, U, y, rng)

    def success_probability(self, U: np.ndarray) -> np.ndarray | None:
        """P(success) (m,) at unit-cube points U (m, d) from the last round's label GP (``None`` if unused)."""
        return None if self._pfeas is None else self._pfeas(np.atleast_2d(U))

    def _acquisition(self, gp: GaussianProcess, y_best_std: float, t: int) -> Callable[[np.ndarray], np.ndarray]:
        xi, pf = self.xi, self._pfeas

        def a(Uq: np.ndarray) -> np.ndarray:
            mu, sd = gp.predict_standardised(Uq)
            ei = expected_improvement(mu, sd, y_best_std, xi)
            return ei if pf is None else ei * pf(Uq)

        return a
