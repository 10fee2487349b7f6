"""The black-box search loop and its methods: GP-UCB, expected improvement, Monte-Carlo, cross-entropy.

Every method shares :class:`Search`: validated bounds (d, 2), an evaluation ``budget``, an initial design of
``n_init`` points, ``batch_size`` q points per later round, optional periodic dimensions, and
``maximize(objective, rng) -> SearchResult`` with a batched ``objective(X (n, d)) -> (n,)``.

* A NaN evaluation is recorded in the history (``SearchResult.y`` keeps the NaN) and skipped: it is never
  fed to the GP / elite set. ``±inf``, a wrong shape, or an objective that returns NaN for every point of the
  budget are errors (:class:`~rtg.errors.SearchError`).
* Model-based methods (:class:`GPUCB`, :class:`ExpectedImprovement`) work in the unit cube: the GP is
  refitted (warm-started L-BFGS-B, multi-start every ``refit_every`` rounds) before each round, the
  acquisition is maximised by DIRECT + L-BFGS-B (:mod:`rtg.bo_search.optimize`), and a batch of q > 1 is
  filled by the *kriging believer* heuristic (the GP is conditioned on its own mean at each chosen point).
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

import contextlib
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from scipy.special import ndtr
from scipy.stats import norm, qmc, rankdata

from rtg.bo_search.acquisition import expected_improvement, srinivas_beta, ucb
from rtg.bo_search.gp import GaussianProcess, GPConfig, _periods, as_bounds
from rtg.bo_search.optimize import InnerConfig, maximize_acquisition
from rtg.errors import ConfigError, SearchError
from rtg.rng import as_generator

__all__ = ["SearchResult", "Search", "GPUCB", "ExpectedImprovement", "RandomSearch", "CEM", "fit_gmm",
           "initial_design", "imse_points", "warp_outputs", "WARPS", "UNINFORMED"]

Objective = Callable[[np.ndarray], np.ndarray]

WARPS = ("none", "rank")
UNINFORMED = ("acquisition", "imse")


def warp_outputs(y: np.ndarray, kind: str) -> np.ndarray:
    """Monotone output warping applied before the GP fit: (n,) -> (n,) float64.

    * ``"none"``: y unchanged (the GP standardises it).
    * ``"rank"``: the Gaussian copula ``Φ⁻¹((rank − ½) / n)`` with tied values sharing their mean rank
      (Salinas et al. 2020). It keeps the order of the observations and nothing else, so a deep floor
      (misses, collisions, points outside a mask) or a heavy tail cannot flatten the structure near the top.
      The incumbent is unchanged (a monotone map keeps the argmax); acquisitions work on the warped scale.
    """
    y = np.asarray(y, dtype=np.float64)
    if kind == "none":
        return y
    if kind == "rank":
        return norm.ppf((rankdata(y, method="average") - 0.5) / y.size)
    raise ConfigError(f"warp: expected one of {WARPS}, found {kind!r}")

_CONTROLLER: object = None


def _single_thread_blas() -> contextlib.AbstractContextManager:
    """Limit BLAS to one thread while a round's points are chosen (restored afterwards).

    The GP's matrices are small (n ≲ a few hundred): multi-threaded BLAS only adds synchronisation, and on a
    shared machine it is several times slower. Uses ``threadpoolctl`` when it is importable (it comes with
    scikit-learn); otherwise does nothing. The objective itself always runs outside this limit.
    """
    global _CONTROLLER
    if _CONTROLLER is None:
        try:
            import threadpoolctl

            _CONTROLLER = threadpoolctl.ThreadpoolController()
        except Exception:  # noqa: BLE001 - optional speed-up only
            _CONTROLLER = False
    if _CONTROLLER is False:
        return contextlib.nullcontext()
    return _CONTROLLER.limit(limits=1, user_api="blas")


@dataclass(frozen=True, eq=False)
class SearchResult:
    """History and outcome of one search.

    Attributes:
        x_best: (d,) float64, the best evaluated point (bounds units).
        y_best: its objective value.
        X: (budget, d) float64, every evaluated point in evaluation order.
        y: (budget,) float64, their values (NaN where the objective returned NaN).
        best_so_far: (budget,) float64, running maximum of ``y`` ignoring NaN (NaN until a finite value).
        n_init: size of the initial design.
        method: method name (``"ucb"``, ``"ei"``, ``"random"``, ``"cem"``).
        round_index: (budget,) int64, the round in which each point was proposed (0 = initial design).
        overhead_s: (rounds,) float64, seconds spent choosing each round's points (model fit + acquisition
            maximisation; sampling for the baselines), excluding the objective.
        n_nan: number of NaN evaluations.
    """

    x_best: np.ndarray
    y_best: float
    X: np.ndarray
    y: np.ndarray
    best_so_far: np.ndarray
    n_init: int
    method: str
    round_index: np.ndarray
    overhead_s: np.ndarray
    n_nan: int = 0
    info: dict = field(default_factory=dict)

    def trials_to(self, threshold: float) -> int | None:
        """1-based number of evaluations until ``best_so_far >= threshold``; ``None`` if never reached."""
        hit = np.nonzero(np.nan_to_num(self.best_so_far, nan=-np.inf) >= threshold)[0]
        return int(hit[0]) + 1 if hit.size else None


def initial_design(n: int, d: int, rng: np.random.Generator, kind: str = "sobol") -> np.ndarray:
    """``n`` points in ``[0, 1]^d``: scrambled Sobol (first n of 2^⌈log2 n⌉), Latin hypercube or uniform.

    Returns:
        (n, d) float64.
    """
    if n == 0:
        return np.zeros((0, d))
    seed = int(rng.integers(2**63 - 1))
    if kind == "sobol":
        m = max(0, math.ceil(math.log2(n)))
        return qmc.Sobol(d, scramble=True, seed=seed).random_base2(m)[:n]
    if kind == "lhs":
        return qmc.LatinHypercube(d, seed=seed).random(n)
    if kind == "random":
        return np.random.default_rng(seed).uniform(size=(n, d))
    raise ConfigError(f"init: expected 'sobol', 'lhs' or 'random', found {kind!r}")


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


class Search:
    """Base class of the search methods (see the module docstring).

    Args:
        bounds: (d, 2) ``[low, high]`` per dimension.
        budget: total number of objective evaluations (≥ n_init, ≥ 1).
        n_init: size of the initial design (default: method-specific).
        batch_size: points per round after the initial design (q ≥ 1).
        periodic: periods per dimension (see :class:`~rtg.bo_search.gp.GaussianProcess`), e.g. ``{3: np.pi}``.
        init: initial design ``"sobol"`` | ``"lhs"`` | ``"random"``.

    Subclasses implement :meth:`_propose`.
    """

    name = "search"
    default_n_init = 5

    def __init__(self, bounds: object, budget: int = 50, *, n_init: int | None = None, batch_size: int = 1,
                 periodic: object = None, init: str = "sobol") -> None:
        self.bounds = as_bounds(bounds)
        self.d = self.bounds.shape[0]
        if not isinstance(budget, (int, np.integer)) or budget < 1:
            raise SearchError(f"budget: expected an integer >= 1, found {budget!r}")
        self.budget = int(budget)
        n_init = min(self.default_n_init, self.budget) if n_init is None else n_init
        if not isinstance(n_init, (int, np.integer)) or n_init < 0:
            raise SearchError(f"n_init: expected an integer >= 0, found {n_init!r}")
        if self.budget < n_init:
            raise SearchError(f"budget: expected at least the initial design (n_init={n_init}), found {budget}")
        self.n_init = int(n_init)
        if not isinstance(batch_size, (int, np.integer)) or batch_size < 1:
            raise SearchError(f"batch_size: expected an integer >= 1, found {batch_size!r}")
        self.batch_size = int(batch_size)
        self.periods = _periods(periodic, self.d)
        if init not in ("sobol", "lhs", "random"):
            raise ConfigError(f"init: expected 'sobol', 'lhs' or 'random', found {init!r}")
        self.init = init
        self._span = self.bounds[:, 1] - self.bounds[:, 0]

    # ------------------------------------------------------------------ helpers

    def to_unit(self, X: np.ndarray) -> np.ndarray:
        """(n, d) bounds units -> unit cube."""
        return (np.asarray(X, dtype=np.float64) - self.bounds[:, 0]) / self._span

    def from_unit(self, U: np.ndarray) -> np.ndarray:
        """(n, d) unit cube -> bounds units."""
        return self.bounds[:, 0] + np.asarray(U, dtype=np.float64) * self._span

    def _evaluate(self, objective: Objective, X: np.ndarray) -> np.ndarray:
        y = np.asarray(objective(X.copy()), dtype=np.float64)
        if y.shape != (X.shape[0],):
            raise SearchError(f"objective: expected an array of shape ({X.shape[0]},) for X of shape {X.shape}, "
                              f"found shape {y.shape}")
        if np.any(np.isinf(y)):
            raise SearchError(f"objective: expected finite values or NaN, found {y[np.isinf(y)][:3].tolist()}")
        return y

    # ------------------------------------------------------------------ the loop

    def maximize(self, objective: Objective, rng: np.random.Generator | int) -> SearchResult:
        """Maximise a batched objective within the budget.

        Args:
            objective: ``objective(X (n, d) float64, bounds units) -> (n,)`` float values (NaN = failed).
            rng: generator (or int seed); the only source of randomness. Same rng state, same result.

        Returns:
            :class:`SearchResult`.

        Raises:
            SearchError: the objective returned a wrong shape or ±inf, or NaN for every point.
        """
        rng = as_generator(rng)
        if not callable(objective):
            raise SearchError(f"objective: expected a callable X (n, d) -> (n,), found {type(objective).__name__}")
        U_hist = np.zeros((0, self.d))
        y_hist = np.zeros(0)
        rounds: list[int] = []
        overhead: list[float] = []
        self._reset(rng)
        r = 0
        while U_hist.shape[0] < self.budget:
            left = self.budget - U_hist.shape[0]
            t0 = time.perf_counter()
            with _single_thread_blas():
                if r == 0 and self.n_init > 0:
                    U = self._initial(min(self.n_init, left), rng)
                else:
                    U = self._propose(min(self.batch_size, left), U_hist, y_hist, rng)
            overhead.append(time.perf_counter() - t0)
            U = np.clip(np.asarray(U, dtype=np.float64).reshape(-1, self.d), 0.0, 1.0)
            y = self._evaluate(objective, self.from_unit(U))
            U_hist = np.vstack([U_hist, U])
            y_hist = np.concatenate([y_hist, y])
            rounds += [r] * U.shape[0]
            r += 1
        finite = np.isfinite(y_hist)
        if not finite.any():
            raise SearchError(f"objective: returned NaN for all {self.budget} evaluated points")
        X = self.from_unit(U_hist)
        ib = int(np.argmax(np.where(finite, y_hist, -np.inf)))
        best = np.fmax.accumulate(np.where(finite, y_hist, np.nan))
        return SearchResult(x_best=X[ib].copy(), y_best=float(y_hist[ib]), X=X, y=y_hist, best_so_far=best,
                            n_init=self.n_init, method=self.name, round_index=np.asarray(rounds, dtype=np.int64),
                            overhead_s=np.asarray(overhead), n_nan=int((~finite).sum()), info=self._info())

    # ------------------------------------------------------------------ hooks

    def _reset(self, rng: np.random.Generator) -> None:
        """Clear per-run state before a search."""

    def _info(self) -> dict:
        return {}

    def _initial(self, n: int, rng: np.random.Generator) -> np.ndarray:
        return initial_design(n, self.d, rng, self.init)

    def _propose(self, q: int, U: np.ndarray, y: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Next q points (q, d) in the unit cube given the history U (n, d), y (n,) (NaN included)."""
        raise NotImplementedError


class RandomSearch(Search):
    """The slides' Monte-Carlo search: every point uniform in the bounds (no initial design)."""

    name = "random"
    default_n_init = 0

    def _propose(self, q: int, U: np.ndarray, y: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        return rng.uniform(size=(q, self.d))


class _GPSearch(Search):
    """Shared GP-based loop: fit the GP on the finite history, maximise ``_acquisition`` (kriging believer)."""

    default_n_init = 5

    def __init__(self, bounds: object, budget: int = 50, *, n_init: int | None = None, batch_size: int = 1,
                 periodic: object = None, init: str = "sobol", gp_config: GPConfig | None = None,
                 inner: InnerConfig | None = None, refit_every: int = 5, n_candidates: int = 3,
                 warp: str = "none", uninformed: str = "acquisition") -> None:
        super().__init__(bounds, budget, n_init=n_init, batch_size=batch_size, periodic=periodic, init=init)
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
            (t = number of the evaluation being chosen; ``beta_scale`` = 0.2, δ = 0.1).
        beta_scale: multiplier of the Srinivas schedule.
        Other arguments: see :class:`Search` and ``_GPSearch`` (gp_config, inner, refit_every, n_candidates,
            warp: output warping before the fit, :func:`warp_outputs`; uninformed: ``"imse"`` | ``"acquisition"``,
            the rule while the finite observations are all equal or absent (module docstring)).
    """

    name = "ucb"

    def __init__(self, bounds: object, budget: int = 50, *, beta: float | str = "srinivas", beta_scale: float = 0.2,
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
        xi: ξ ≥ 0, in units of the standard deviation of the observed outputs.
        failure_below: threshold at or below which an evaluation counts as a failure, or ``None`` (plain EI).
        label_fit: ``"every"`` or ``"multistart"``, when the label GP's hyperparameters are refitted.
        Other arguments: see :class:`GPUCB`.
    """

    name = "ei"

    def __init__(self, bounds: object, budget: int = 50, *, xi: float = 0.01, failure_below: float | None = None,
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
