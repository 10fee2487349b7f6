"""Standard-function benchmark of the search methods: simple regret on test functions with known optima.

Problems: :data:`rtg.bo_search.functions.TEST_FUNCTIONS` (Branin, log Goldstein–Price, Hartmann-3,
Hartmann-6, Levy-4, Rosenbrock-4, Michalewicz-5), each at budgets ``k · d`` for every k of
:attr:`FunctionBenchConfig.budget_factors` (10 · d and 20 · d by default), every method run from scratch
for every (function, budget, seed): seed r uses ``np.random.default_rng([seed, r])``. The simple regret
after n evaluations is ``f_max − max_{i ≤ n} f(x_i)`` (0 at the optimum).

Methods (:data:`FUNCTION_METHODS`): rtg's registry (:data:`rtg.bo_search.METHODS`, each with its library
defaults: ``GPUCB(bounds, budget)``, ...) and the optional peers of :mod:`rtg.bench.bo_peers`, each twice:

* ``skopt`` — scikit-optimize's documented defaults (``Optimizer``: GP, ``gp_hedge``, 10 random initial
  points); ``skopt-rec`` — the settings its documentation recommends for a small budget: a Latin-hypercube
  initial design (``initial_point_generator="lhs"``, the space-filling designs of its "Comparing initial point
  generation methods" example, run on Hartmann-6 and Branin) of 2 (d + 1) points.
* ``botorch`` — the BoTorch tutorials' loop (``SingleTaskGP`` with its default priors, ``Standardize``,
  ``LogExpectedImprovement``, ``optimize_acqf`` with 10 restarts and 512 raw samples, 2 (d + 1) Sobol initial
  points); ``botorch-rec`` — the settings of Ax, BoTorch's recommended front end: max(5, 2 d) Sobol initial
  points and ``optimize_acqf`` with 20 restarts and 1024 raw samples.

Methods that do not look at their budget (every one but CEM, whose population sizes follow it: see
:data:`BUDGET_AWARE`) make the same first 10 · d evaluations whatever the budget, so their shorter budgets
are read off the prefix of the longest run (the same numbers a separate run would give, at a third less cost).

Resumable: every finished (function, budget, method, seed) cell is appended as one JSON line to a
checkpoint file (``<json>.cells.jsonl``) and read back instead of recomputed. A cell depends only on its
function, budget, method, base seed and run index, so a checkpoint also serves a run with more seeds, methods
or functions (cells run seed by seed); one of another base seed is refused.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from rtg.bench.bo_peers import PEERS, peer_available
from rtg.bench.plots import save_figure
from rtg.bo_search.functions import TEST_FUNCTIONS, TestFunction
from rtg.bo_search.grasp_search import METHODS
from rtg.bo_search.search import Search
from rtg.errors import ConfigError
from rtg.jsonio import complete_lines, dumps

__all__ = ["FUNCTION_METHODS", "FunctionBenchConfig", "run_function_benchmark", "make_method", "summarise"]


def _peer(name: str, **fixed: object) -> Callable[[TestFunction, int], Search]:
    def make(fn: TestFunction, budget: int) -> Search:
        kw = {k: (v(fn.d, budget) if callable(v) else v) for k, v in fixed.items()}
        return PEERS[name](fn.bounds, budget, **kw)

    return make


def _rtg(name: str) -> Callable[[TestFunction, int], Search]:
    def make(fn: TestFunction, budget: int) -> Search:
        return METHODS[name](fn.bounds, budget)

    return make


def _init_2d1(d: int, budget: int) -> int:
    return min(2 * (d + 1), budget)


FUNCTION_METHODS: dict[str, Callable[[TestFunction, int], Search]] = {
    **{m: _rtg(m) for m in METHODS},
    "skopt": _peer("skopt"),
    "skopt-rec": _peer("skopt", n_init=_init_2d1, initial_point_generator="lhs"),
    "botorch": _peer("botorch"),
    "botorch-rec": _peer("botorch", n_init=lambda d, b: min(max(5, 2 * d), b), num_restarts=20, raw_samples=1024),
}
"""Benchmark methods by name: ``make(function, budget) -> Search`` (module docstring)."""

BUDGET_AWARE: frozenset[str] = frozenset({"cem"})
"""Methods whose proposals depend on the budget (run once per budget); the others run once, at the largest."""

_PEER_MODULE = {"skopt": "skopt", "skopt-rec": "skopt", "botorch": "botorch", "botorch-rec": "botorch"}


def make_method(name: str, fn: TestFunction, budget: int) -> Search:
    """The search ``name`` (a key of :data:`FUNCTION_METHODS`) on ``fn`` with ``budget`` evaluations."""
    if name not in FUNCTION_METHODS:
        raise ConfigError(f"method: expected one of {sorted(FUNCTION_METHODS)}, found {name!r}")
    return FUNCTION_METHODS[name](fn, budget)


@dataclass(frozen=True)
class FunctionBenchConfig:
    """Settings of :func:`run_function_benchmark` (the ``rtg bench bo-functions`` options).

    Attributes:
        functions: test functions (keys of :data:`rtg.bo_search.functions.TEST_FUNCTIONS`).
        methods: search methods (keys of :data:`FUNCTION_METHODS`); peers whose library is missing are refused.
        seeds: runs per (function, budget, method).
        budget_factors: budgets as multiples of the dimension (10 and 20: budgets 10 · d and 20 · d).
        seed: base seed; run r uses ``np.random.default_rng([seed, r])``.
    """

    functions: tuple[str, ...] = tuple(TEST_FUNCTIONS)
    methods: tuple[str, ...] = ("ucb", "ei", "random", "cem", "skopt", "skopt-rec", "botorch", "botorch-rec")
    seeds: int = 20
    budget_factors: tuple[int, ...] = (10, 20)
    seed: int = 0

    def __post_init__(self) -> None:
        for f in self.functions:
            if f not in TEST_FUNCTIONS:
                raise ConfigError(f"FunctionBenchConfig.functions: expected names from {sorted(TEST_FUNCTIONS)}, "
                                  f"found {f!r}")
        for m in self.methods:
            if m not in FUNCTION_METHODS:
                raise ConfigError(f"FunctionBenchConfig.methods: expected names from {sorted(FUNCTION_METHODS)}, "
                                  f"found {m!r}")
            if m in _PEER_MODULE and not peer_available(_PEER_MODULE[m]):
                raise ConfigError(f"FunctionBenchConfig.methods: {m} needs {_PEER_MODULE[m]} "
                                  f"(pip install 'rtg[peers]')")
        if self.seeds < 1 or not self.budget_factors or min(self.budget_factors) < 1:
            raise ConfigError(f"FunctionBenchConfig: seeds >= 1 and budget factors >= 1 expected, found "
                              f"{self.seeds}, {self.budget_factors}")

    def as_dict(self) -> dict:
        """The config as it reads back from JSON."""
        return json.loads(dumps({k: (list(v) if isinstance(v, tuple) else v) for k, v in asdict(self).items()},
                                indent=None))


def _key(fn: str, budget: int, method: str, seed: int) -> str:
    return f"{fn}|{budget}|{method}|{seed}"


def _load_cells(path: Path | None, cfg: dict, *, repair: bool = True) -> dict[str, dict]:
    """Finished cells of an interrupted run (JSON lines; a torn last line is dropped, and with ``repair`` cut
    from the file, :func:`~rtg.jsonio.complete_lines`)."""
    if path is None or not path.exists():
        return {}
    lines = complete_lines(path, repair=repair)
    if not lines:
        return {}
    try:
        head = json.loads(lines[0])
    except ValueError as e:
        raise ConfigError(f"{path}: not a bo-functions checkpoint ({e}); delete it to start afresh") from e
    if head.get("config", {}).get("seed") != cfg["seed"]:
        raise ConfigError(f"{path}: checkpoint of another base seed; run with --seed "
                          f"{head.get('config', {}).get('seed')} or delete it")
    cells = {}
    for ln in lines[1:]:
        try:
            c = json.loads(ln)
        except ValueError:
            continue  # a record appended onto a torn line by a run from before the repair
        cells[c["key"]] = c
    return cells


def run_cell(fn: TestFunction, budget: int, method: str, seed: int, run: int) -> dict:
    """One search: regret curve (budget,), final regret, ms per iteration (median over its rounds)."""
    res = make_method(method, fn, budget).maximize(fn.f, np.random.default_rng([seed, run]))
    regret = np.maximum(fn.f_max - np.nan_to_num(res.best_so_far, nan=-np.inf), 0.0)
    rounds = res.overhead_s[1:] if res.overhead_s.size > 1 else res.overhead_s  # after the initial design
    return {"regret": regret.tolist(), "final": float(regret[-1]), "ms_per_iter": float(np.median(rounds) * 1e3),
            "ms_total": float(res.overhead_s.sum() * 1e3)}


def _q(v: np.ndarray) -> dict:
    return {"median": float(np.median(v)), "q1": float(np.percentile(v, 25)), "q3": float(np.percentile(v, 75))}


def summarise(cells: list[dict]) -> dict:
    """Median and quartiles of the final regret, the median curve and the time per iteration of one method."""
    R = np.array([c["regret"] for c in cells])
    return {**_q(R[:, -1]), "n_seeds": int(R.shape[0]), "curve_median": np.median(R, axis=0).tolist(),
            "curve_q1": np.percentile(R, 25, axis=0).tolist(), "curve_q3": np.percentile(R, 75, axis=0).tolist(),
            "ms_per_iter": float(np.median([c["ms_per_iter"] for c in cells]))}


def run_function_benchmark(cfg: FunctionBenchConfig, *, checkpoint: Path | None = None, plot_dir: Path | None = None,
                           progress: bool = True, run_missing: bool = True) -> dict:
    """Run every (function, budget, method, seed) cell (resuming from ``checkpoint``) and summarise.

    With ``run_missing=False`` nothing is run: the cells already in ``checkpoint`` (up to ``cfg.seeds`` per
    method) are summarised, each method over the seeds it has (``n_seeds``; a method without any is left out).

    Returns:
        JSON-ready dict: ``results[function][str(budget)][method]`` = ``{"median", "q1", "q3", "n_seeds",
        "curve_median", "curve_q1", "curve_q3", "ms_per_iter"}`` (simple regret), per function ``f_max``,
        ``d``, ``budgets``; ``config``; ``plots``.
    """
    from tqdm import tqdm

    cfg_dict = cfg.as_dict()
    cells = _load_cells(checkpoint, cfg_dict, repair=run_missing)
    fh = None
    if checkpoint is not None:
        checkpoint.parent.mkdir(parents=True, exist_ok=True)
        if not checkpoint.exists() or not checkpoint.read_text().strip():
            checkpoint.write_text(dumps({"config": cfg_dict}, indent=None) + "\n")
        fh = checkpoint.open("a")
    kmax = max(cfg.budget_factors)
    # seed-major: an interrupted run has its first seeds complete everywhere
    plan = [(f, k * TEST_FUNCTIONS[f].d, m, r) for r in range(cfg.seeds) for m in cfg.methods for f in cfg.functions
            for k in sorted(set(cfg.budget_factors)) if k == kmax or m in BUDGET_AWARE]
    bar = tqdm(total=len(plan), desc="bench bo-functions", disable=not progress)
    if not run_missing:
        plan = []
    try:
        for f, b, m, r in plan:
            key = _key(f, b, m, r)
            if key not in cells:
                cells[key] = {"key": key, **run_cell(TEST_FUNCTIONS[f], b, m, cfg.seed, r)}
                if fh is not None:
                    fh.write(dumps(cells[key], indent=None) + "\n")
                    fh.flush()
            bar.update(1)
    finally:
        bar.close()
        if fh is not None:
            fh.close()
    results: dict = {}
    for f in cfg.functions:
        fn = TEST_FUNCTIONS[f]
        budgets = [k * fn.d for k in cfg.budget_factors]
        results[f] = {"d": fn.d, "f_max": fn.f_max, "budgets": budgets}
        bmax = max(budgets)
        for b in budgets:
            results[f][str(b)] = {}
            for m in cfg.methods:
                own = b == bmax or m in BUDGET_AWARE
                runs = [c for r in range(cfg.seeds) if (c := cells.get(_key(f, b if own else bmax, m, r)))]
                if not runs:
                    continue
                if not own:  # the prefix of the longest run
                    runs = [{**c, "regret": c["regret"][:b]} for c in runs]
                results[f][str(b)][m] = {**summarise(runs), "from_run_of": b if own else bmax}
    plots = _plot(results, plot_dir) if plot_dir is not None else []
    return {"config": cfg_dict, "results": results, "plots": plots}


def _plot(results: dict, out: Path) -> list[str]:
    """One PNG per function: median simple regret (log scale) against evaluations, quartiles shaded."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for f, e in results.items():
        budgets = e["budgets"]
        fig, axes = plt.subplots(1, len(budgets), figsize=(5.0 * len(budgets), 3.6), squeeze=False)
        for ax, b in zip(axes[0], budgets):
            for m, s in e[str(b)].items():
                t = np.arange(1, len(s["curve_median"]) + 1)
                floor = 1e-8  # log axis: regret 0 drawn at 1e-8
                line, = ax.plot(t, np.maximum(s["curve_median"], floor), label=m)
                ax.fill_between(t, np.maximum(s["curve_q1"], floor), np.maximum(s["curve_q3"], floor),
                                color=line.get_color(), alpha=0.12)
            ax.set_yscale("log")
            ax.set_title(f"{f} (d = {e['d']}), budget {b}")
            ax.set_xlabel("evaluations")
            ax.set_ylabel("simple regret (median, quartiles)")
        axes[0, 0].legend(fontsize=7, ncol=2)
        paths.append(save_figure(fig, out / f"convergence_{f}.png", 100))
    return paths


def format_table(out: dict) -> list[str]:
    """Text lines: median [q1, q3] final regret per function, budget and method."""
    lines = []
    methods = out["config"]["methods"]
    for f, e in out["results"].items():
        for b in e["budgets"]:
            cells = "  ".join(f"{m} {e[str(b)][m]['median']:.3g} [{e[str(b)][m]['q1']:.2g},"
                              f"{e[str(b)][m]['q3']:.2g}] n={e[str(b)][m]['n_seeds']}"
                              for m in methods if m in e[str(b)])
            lines.append(f"{f:<16} {b:>4}  {cells}")
    return lines
