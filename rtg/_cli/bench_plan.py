"""``rtg bench plan``: seconds from files to grasp (``rtg plan``) on 640×480 World scenes.

JSON keys: ``searches`` ({search: median seconds per stage: ``load``, ``validate``, ``discover``, ``select``,
``search``, ``pose``, ``total``}), ``model_load_seconds`` (torch import + checkpoint load, paid once per
process), ``grasps_found`` (scenes with a grasp, per search), ``config``.
"""

from __future__ import annotations

import argparse

from rtg._cli._common import add_json_argument, emit


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.description = __doc__
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.add_argument("--scenes", type=int, default=5)
    parser.add_argument("--searches", default="ucb,ei,random,cem")
    parser.add_argument("--budget", type=int, default=50)
    parser.add_argument("--seed", type=int, default=0)
    add_json_argument(parser)


def run(args: argparse.Namespace) -> int:
    from rtg.bench.plan import run_plan_benchmark

    emit(run_plan_benchmark(scenes=args.scenes, searches=tuple(args.searches.split(",")), budget=args.budget,
                            seed=args.seed), args.json)
    return 0
