"""``rtg bench sim``: render ms per frame, simulation steps per second, reset time.

JSON keys: ``render_ms_per_frame``, ``steps_per_second``, ``realtime_factor`` (steps/s × time step),
``reset_seconds_median``/``_max``, ``baseline_empty_render_ms``, ``baseline_empty_steps_per_second`` (an
empty client with a floor, same run), ``render_ratio_to_empty``, ``steps_ratio_to_empty``, ``config``.
"""

from __future__ import annotations

import argparse

from rtg._cli._common import add_json_argument, emit
from rtg._cli._config_args import Opt, add_config_arguments, config_from_args


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from rtg.bench.sim import SimBenchConfig
    from rtg.sim.config import SPLITS

    parser.description = __doc__
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    add_config_arguments(parser, SimBenchConfig, {
        "scenes": None, "frames": None, "steps": None, "num_objects": "--objects",
        "object_split": Opt("--split", choices=SPLITS), "seed": None,
    })
    add_json_argument(parser)


def run(args: argparse.Namespace) -> int:
    from rtg.bench.sim import SimBenchConfig, run_sim_benchmark

    emit(run_sim_benchmark(config_from_args(SimBenchConfig, args)), args.json)
    return 0
