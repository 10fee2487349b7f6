"""The black-box search loop shared by every method: :class:`Search` and its :class:`SearchResult`.

Every method shares :class:`Search`: validated bounds (d, 2), an evaluation ``budget``, an initial design of
``n_init`` points, ``batch_size`` q points per later round, optional periodic dimensions, and
``maximize(objective, rng) -> SearchResult`` with a batched ``objective(X (n, d)) -> (n,)``. A method implements
one hook, ``_propose(q, U, y, rng)``, in the unit cube. The methods: GP-UCB and expected improvement in
:mod:`rtg.bo_search.gp_search`, the Monte-Carlo and cross-entropy baselines in :mod:`rtg.bo_search.baselines`.

A NaN evaluation is recorded in the history (``SearchResult.y`` keeps the NaN) and skipped: it is never fed to
the GP / elite set. ``±inf``, a wrong shape, or an objective that returns NaN for every point of the budget are
errors (:class:`~rtg.errors.SearchError`).
"""

from __future__ import annotations

import contextlib
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from scipy.stats import qmc

from rtg.bo_search.gp import _periods, as_bounds
from rtg.errors import ConfigError, SearchError
from rtg.rng import as_generator

__all__ = ["SearchResult", "Search", "initial_design", "Objective"]

Objective = Callable[[np.ndarray], np.ndarray]

_CONTROLLER: object = None


def _single_thread_blas() -> contextlib.AbstractContextManager:
    """Limit BLAS to one thread while a round's points are chosen (restored afterwards).

    The GP's matrices are small (n ≲ a few hundred): multi-threaded BLAS only adds synchronisation, and on a
    shared machine it is several times slower. Uses ``threadpoolctl`` (a dependency of rtg); where it cannot
    inspect the process's libraries it does nothing. The objective itself always runs outside this limit.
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


class Search:
    """Base class of the search methods (see the module docstring).

    Args:
        bounds: (d, 2) ``[low, high]`` per dimension.
        budget: total number of objective evaluations (≥ n_init, ≥ 1).
        n_init: size of the initial design (default: method-specific).
        batch_size: points per round after the initial design (q ≥ 1).
        periodic: periods per dimension (see :class:`~rtg.bo_search.gp.GaussianProcess`), e.g. ``{3: np.pi}``.
        init: initial design ``"sobol"`` | ``"lhs"`` | ``"random"``.
        design_map: maps the design's unit points (n, d) to the unit points (n, d) evaluated instead, or None;
            it applies to the initial design and to the points a random search draws. The grasp search maps
            the centre's coordinates onto the target's mask with it (:meth:`GraspObjective.design_map
            <rtg.bo_search.grasp_search.GraspObjective.design_map>`) when no design point falls on the mask.

    Subclasses implement :meth:`_propose`.
    """

    name = "search"
    default_n_init = 5

    def __init__(self, bounds: object, budget: int = 50, *, n_init: int | None = None, batch_size: int = 1,
                 periodic: object = None, init: str = "sobol",
                 design_map: Callable[[np.ndarray], np.ndarray] | None = None) -> None:
        self.bounds = as_bounds(bounds)
        self.d = self.bounds.shape[0]
        if not isinstance(budget, (int, np.integer)) or budget < 1:
            raise SearchError(f"budget: expected an integer >= 1, found {budget!r}")
        self.budget = int(budget)
        n_init = min(self._default_n_init(), self.budget) if n_init is None else n_init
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
        if design_map is not None and not callable(design_map):
            raise ConfigError(f"design_map: expected None or a callable U (n, d) -> (n, d), found "
                              f"{type(design_map).__name__}")
        self.design_map = design_map
        self._span = self.bounds[:, 1] - self.bounds[:, 0]

    # ------------------------------------------------------------------ helpers

    def _default_n_init(self) -> int:
        """The initial design's size when ``n_init`` is not given (``default_n_init``; see the subclasses)."""
        return int(self.default_n_init)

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
        return self._design(initial_design(n, self.d, rng, self.init))

    def _design(self, U: np.ndarray) -> np.ndarray:
        """Design points (n, d) in the unit cube through ``design_map`` (unchanged without one)."""
        if self.design_map is None:
            return U
        V = np.asarray(self.design_map(U), dtype=np.float64)
        if V.shape != U.shape:
            raise SearchError(f"design_map: expected shape {U.shape}, found {V.shape}")
        return V

    def _propose(self, q: int, U: np.ndarray, y: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Next q points (q, d) in the unit cube given the history U (n, d), y (n,) (NaN included)."""
        raise NotImplementedError
