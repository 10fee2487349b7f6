"""``rtg bench bo``: the seed paper's grasp-search benchmark (trials to 20 / 10 / 5 % of the optimum).

JSON (``--json PATH``):

* ``results[dims][object][method]["trials_to"][level]`` = ``{"median", "q1", "q3", "n_seeds", "n_reached"}``,
  dims ``"2"``/``"4"``, level ``"20"``/``"10"``/``"5"``; a run that never reaches a level counts as budget + 1;
* ``results[dims][object]["optimum"]``: ``y_star``, ``y_grid``, ``x_grid``, ``grid_points``, ``optimum_source``;
* ``results[dims][object][method]``: also ``curve_median`` (median best-so-far / y* per trial),
  ``final_median``, ``seconds``;
* ``overhead``: ms per iteration (GP fit + acquisition) at 100 observations in 4-D, BLAS on one thread, with
  ``baseline`` timings measured in the same run (``cholesky_ms``, ``sklearn_fit_ms``) and the ratios
  ``ratio_cholesky`` / ``ratio_sklearn_fit`` per method;
* ``config.metric``: ``signed`` (default; ε in force closure, minus the wrench-space distance to force closure
  otherwise, misses/collisions at a floor below every signed value) or ``eps`` (0 without force closure).
  Levels are always ``best_so_far ≥ (1 − p/100) · y*`` with y* > 0 the optimum of ε (equal for both
  metrics, since the signed value is ε wherever it is positive), so only force-closure grasps count;
* ``config.normal_model``: the contact-normal model (``--normal-model crease|patch|pad``, default ``crease``,
  :mod:`rtg.grasp.contacts`);
* ``config``, ``paper`` (the seed table), ``plots`` (PNG paths), ``wall_seconds``.

Tuned EI defaults (method-level, the same for every object): ``--failure-aware`` (EI × P(success), a label
GP on misses/collisions at the problem's floor) and ``--ei-xi 0.5``; ``--no-failure-aware --ei-xi 0.01``
gives the earlier plain-EI benchmark. GP-UCB and EI start from ``--n-init 1`` random trial (the paper's protocol;
``--n-init 3`` gives the tables before it became the default). The star prism's paper figure (105 trials) needs
``--budget 120``.

With ``--json PATH`` the finished parts (each object's grid optimum, each method's seeds) are kept in
``PATH.partial`` as they finish; ``--resume`` continues an interrupted run from it (same options, same
result), and a finished run deletes it.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from rtg._cli._common import comma_list
from rtg.bench.bo import BENCH_METHODS, PRIMITIVES, BenchConfig, measure_overhead, run_benchmark, save_json
from rtg.bo_search.search import UNINFORMED
from rtg.errors import ConfigError
from rtg.grasp.types import NORMAL_MODELS

__all__ = ["add_arguments", "run"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.epilog = __doc__
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.add_argument("--objects", type=comma_list, default=PRIMITIVES,
                        help="comma-separated primitives (default: all six)")
    parser.add_argument("--methods", type=comma_list, default=("ucb", "ei", "random", "cem"),
                        help=f"comma-separated methods from {sorted(BENCH_METHODS)}")
    parser.add_argument("--repeats", type=int, default=20, help="seeds per object and method (default 20)")
    parser.add_argument("--budget", type=int, default=60, help="trials per search (default 60)")
    parser.add_argument("--dims", type=comma_list, default=("2",), help="'2', '4' or '2,4' (default 2)")
    parser.add_argument("--seed", type=int, default=0, help="base seed")
    parser.add_argument("--metric", choices=("signed", "eps"), default="signed",
                        help="objective: signed Ferrari-Canny (default) or plain epsilon")
    parser.add_argument("--uninformed", choices=UNINFORMED, default="acquisition",
                        help="GP-UCB and EI while every observation is equal (all misses): the plain acquisition "
                             "(default) or the point that most reduces the integrated variance ('imse')")
    parser.add_argument("--warp", choices=("rank", "none"), default="rank",
                        help="output warping of the GP methods (default rank: Gaussian copula)")
    parser.add_argument("--failure-aware", action=argparse.BooleanOptionalAction, default=True,
                        help="EI weighted by P(success) from a label GP on misses/collisions (default on)")
    parser.add_argument("--ei-xi", type=float, default=0.5, help="EI exploration margin xi (default 0.5, tuned)")
    parser.add_argument("--n-init", type=int, default=1,
                        help="initial design of GP-UCB and EI (default 1: the paper's single random first trial)")
    parser.add_argument("--normal-model", choices=NORMAL_MODELS, default="crease",
                        help="contact normals: 'crease' (default: the dataset's 'patch' model, except that a pad "
                             "pressing on an edge or tip pushes along its own normal), 'patch' (the dataset's: the "
                             "surface normal where the rays land) or 'pad' (the pad's normal at tangent points "
                             "too)")
    parser.add_argument("--grid-2d", type=int, default=61, help="grid points per axis of the 2-D optimum (default 61)")
    parser.add_argument("--pad-rays", type=int, default=3, help="rays per pad side of the contacts (default 3)")
    parser.add_argument("--crease-angle", type=float, default=30.0,
                        help="the crease model's threshold on the touched face's lean, degrees (default 30)")
    parser.add_argument("--json", type=Path, default=None, help="write the results here")
    parser.add_argument("--out", type=Path, default=None, help="folder for the convergence PNGs")
    parser.add_argument("--no-overhead", action="store_true", help="skip the per-iteration overhead measurement")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.add_argument("--resume", action="store_true",
                        help="continue an interrupted run from JSON.partial (needs --json and the same options)")


def run(args: argparse.Namespace) -> int:
    cfg = BenchConfig(objects=tuple(args.objects), methods=tuple(args.methods), repeats=args.repeats,
                      budget=args.budget, dims=tuple(args.dims), seed=args.seed, metric=args.metric,
                      warp=args.warp, uninformed=args.uninformed, failure_aware=args.failure_aware,
                      ei_xi=args.ei_xi,
                      normal_model=args.normal_model, n_init=args.n_init, pad_rays=args.pad_rays,
                      crease_angle=args.crease_angle, grid_2d=args.grid_2d)
    t0 = time.perf_counter()
    partial = None if args.json is None else Path(str(args.json) + ".partial")
    if args.resume and partial is None:
        raise ConfigError("--resume: needs --json PATH (the checkpoint is PATH.partial)")
    if partial is not None and partial.exists() and not args.resume:
        partial.unlink()  # a fresh run
    out = run_benchmark(cfg, progress=not args.quiet, plot_dir=args.out, checkpoint=partial)
    if not args.no_overhead:
        out["overhead"] = measure_overhead()
    out["wall_seconds"] = time.perf_counter() - t0
    for dims, objs in out["results"].items():
        print(f"{dims}-D  trials to 20/10/5 % (median [q1, q3]; reached/seeds)")
        for obj, e in objs.items():
            for m in cfg.methods:
                tt = e[m]["trials_to"]
                cells = "  ".join(f"{tt[lv]['median']:5.1f} [{tt[lv]['q1']:.0f},{tt[lv]['q3']:.0f}] "
                                  f"{tt[lv]['n_reached']}/{tt[lv]['n_seeds']}" for lv in ("20", "10", "5"))
                print(f"  {obj:<11} {m:<7} {cells}")
    if "overhead" in out:
        o = out["overhead"]
        b = o["baseline"]
        sk = "" if b["sklearn_fit_ms"] is None else f", sklearn GP fit {b['sklearn_fit_ms']:.1f} ms"
        print(f"overhead at {o['n_obs']} obs, {o['d']}-D: ucb {o['ucb']['ms_per_iter']:.1f} ms/iter, "
              f"ei {o['ei']['ms_per_iter']:.1f} ms/iter, failure-aware ei {o['ei_fa']['ms_per_iter']:.1f} ms/iter "
              f"(baselines: Cholesky solve {b['cholesky_ms']:.3f} ms{sk})")
    if args.json is not None:
        save_json(out, args.json)
        partial.unlink(missing_ok=True)
    return 0
