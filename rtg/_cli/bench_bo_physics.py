"""``rtg bench bo-physics``: the grasp-search benchmark's quality against the hand's close-and-lift.

Every grasp of a grid over each primitive's 2-D benchmark box is scored by each contact-normal model
(``patch``, ``pad``, ``crease``) and tried by the free-floating Panda hand (approach, close, lift, hold) on the
primitive standing on a plane; see :mod:`rtg.bench.bo_physics`.

JSON: ``objects[name]``: ``grasps``, ``lifted``, ``settled_shift_m``, ``settled_rotation_deg``, ``seconds``,
``models[model]``: ``force_closure``, ``agreement`` (force closure = lifted), ``lifted_not_force_closure``,
``force_closure_not_lifted``, ``optimum``, ``top20``/``top10`` (``grasps`` within 20 / 10 % of the model's
optimum and how many of them ``lifted``); ``top20_overlap["a|b"]``: grasps in both models' top-20 % sets;
``config``.
"""

from __future__ import annotations

import argparse

from rtg._cli._common import add_json_argument, comma_list, emit
from rtg.grasp.types import NORMAL_MODELS


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from rtg.bench.bo import PRIMITIVES

    parser.description = __doc__
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.add_argument("--objects", type=comma_list, default=PRIMITIVES,
                        help="comma-separated primitives (default all six)")
    parser.add_argument("--grid", type=int, default=41, help="grid points per axis (default 41)")
    parser.add_argument("--normal-models", type=comma_list, default=NORMAL_MODELS,
                        help=f"comma-separated contact-normal models (default {','.join(NORMAL_MODELS)})")
    add_json_argument(parser)


def run(args: argparse.Namespace) -> int:
    from rtg.bench.bo_physics import physics_check

    emit(physics_check(args.objects, grid=args.grid, normal_models=args.normal_models), args.json)
    return 0
