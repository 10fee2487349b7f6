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

from rtg._cli._common import add_json_argument, emit
from rtg._cli._config_args import Opt, add_config_arguments, kwargs_from_args
from rtg.grasp.types import NORMAL_MODELS


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from rtg.bench.bo import PRIMITIVES
    from rtg.bench.bo_physics import physics_check

    parser.description = __doc__
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    add_config_arguments(parser, physics_check, {
        "objects": Opt(choices=PRIMITIVES, default=PRIMITIVES), "grid": None,
        "normal_models": Opt(choices=NORMAL_MODELS), "mu": None,
    })
    add_json_argument(parser)


def run(args: argparse.Namespace) -> int:
    from rtg.bench.bo_physics import physics_check

    emit(physics_check(**kwargs_from_args(physics_check, args)), args.json)
    return 0
