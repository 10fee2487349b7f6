"""``rtg bench bo-functions``: simple regret of the search methods on standard test functions.

JSON (``--json PATH``, default ``bench/bo_functions/bench.json``):

* ``results[function][budget][method]`` = ``{"median", "q1", "q3", "n_seeds", "curve_median", "curve_q1",
  "curve_q3", "ms_per_iter"}``: the simple regret ``f_max − best so far`` after the budget (median and
  quartiles over the seeds), its median / quartile curves per evaluation, and the median milliseconds a method
  spends choosing one round's points (model fit + acquisition; contended on a shared machine);
* ``results[function]``: also ``d``, ``f_max``, ``budgets`` (``--budget-factors`` × d);
* ``overhead``: GP-UCB / EI ms per iteration at 100 observations in 4-D, BLAS on one thread
  (:func:`rtg.bench.bo.measure_overhead`), and under ``peers`` the installed peers' on the same history,
  unless ``--no-overhead``;
* ``config``, ``plots`` (one ``convergence_<function>.png`` per function under ``--out``), ``wall_seconds``.

Finished (function, budget, method, seed) cells are appended to ``PATH.cells.jsonl`` as they finish (seed by
seed); ``--resume`` continues an interrupted run from it, and a finished run keeps it. A cell depends only on
its function, budget, method, base ``--seed`` and run index, so ``--resume`` with fewer ``--seeds`` summarises
the seeds already finished, and with more seeds or methods runs only the missing cells; ``--summarise-only``
runs nothing and summarises each method over the seeds it has (``n_seeds``). Methods that ignore
their budget (all but CEM) run once, at the largest budget; the shorter budgets are read off that run's prefix.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from rtg._cli._config_args import Opt, add_config_arguments, config_from_args
from rtg.bench.bo import measure_overhead, save_json
from rtg.bench.bo_functions import FUNCTION_METHODS, FunctionBenchConfig, format_table, run_function_benchmark
from rtg.bo_search.functions import TEST_FUNCTIONS

__all__ = ["add_arguments", "run"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.epilog = __doc__
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    add_config_arguments(parser, FunctionBenchConfig, {
        "functions": Opt(choices=tuple(TEST_FUNCTIONS)), "methods": Opt(choices=tuple(FUNCTION_METHODS)),
        "seeds": None, "budget_factors": None, "seed": None,
    })
    parser.add_argument("--json", type=Path, default=Path("bench/bo_functions/bench.json"),
                        help="write the results here (default: bench/bo_functions/bench.json)")
    parser.add_argument("--out", type=Path, default=None,
                        help="folder for the convergence PNGs (default: the JSON's folder)")
    parser.add_argument("--no-overhead", action="store_true", help="skip the per-iteration overhead measurement")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.add_argument("--resume", action="store_true", help="continue an interrupted run from JSON.cells.jsonl")
    parser.add_argument("--summarise-only", action="store_true",
                        help="run nothing: summarise the cells JSON.cells.jsonl already holds (each method over "
                             "the seeds it has, n_seeds)")


def run(args: argparse.Namespace) -> int:
    cfg = config_from_args(FunctionBenchConfig, args)
    t0 = time.perf_counter()
    cells = Path(str(args.json) + ".cells.jsonl")
    if cells.exists() and not (args.resume or args.summarise_only):
        cells.unlink()  # a fresh run
    out = run_function_benchmark(cfg, checkpoint=cells, plot_dir=args.out or args.json.parent,
                                 progress=not args.quiet, run_missing=not args.summarise_only)
    if not args.no_overhead:
        out["overhead"] = measure_overhead(peers=True)
    out["wall_seconds"] = time.perf_counter() - t0
    print("simple regret after the budget: median [q1, q3]")
    for line in format_table(out):
        print(line)
    if "overhead" in out:
        o = out["overhead"]
        print(f"overhead at {o['n_obs']} obs, {o['d']}-D: ucb {o['ucb']['ms_per_iter']:.1f} ms/iter, "
              f"ei {o['ei']['ms_per_iter']:.1f} ms/iter")
    save_json(out, args.json)
    return 0
