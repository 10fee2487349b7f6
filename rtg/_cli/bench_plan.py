"""``rtg bench plan``: seconds from files to grasp (``rtg plan``) on 640×480 World scenes.

JSON keys: ``searches`` ({search: median seconds per stage: ``load``, ``validate``, ``discover``, ``select``,
``view`` (top-down view only), ``search``, ``pose``, ``total``}), ``model_load_seconds`` (torch import +
checkpoint load, paid once per process), ``grasps_found`` and ``top_down_views`` (scenes with a grasp, and
scenes planned in the virtual top-down view, per search), ``quality`` (per search: the network's quality of
the grasp found, ``mean`` and ``per_scene``), ``config``.
"""

from __future__ import annotations

import argparse

from rtg._cli._common import add_json_argument, emit
from rtg._cli._config_args import Opt, add_config_arguments, kwargs_from_args


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from rtg.bench.plan import run_plan_benchmark

    parser.description = __doc__
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    from rtg.sim.config import SCENES

    add_config_arguments(parser, run_plan_benchmark, {"scenes": None, "searches": None, "budget": None, "seed": None,
                                                      "scene": Opt(choices=SCENES)})
    add_json_argument(parser)


def run(args: argparse.Namespace) -> int:
    from rtg.bench.plan import run_plan_benchmark

    emit(run_plan_benchmark(**kwargs_from_args(run_plan_benchmark, args)), args.json)
    return 0
