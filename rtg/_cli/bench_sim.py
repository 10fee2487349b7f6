"""``rtg bench sim``: render ms per frame, simulation steps per second, reset time.

JSON keys: ``render_ms_per_frame``, ``steps_per_second``, ``realtime_factor`` (steps/s × time step),
``reset_seconds_median``/``_max``, ``baseline_empty_render_ms``, ``baseline_empty_steps_per_second`` (an
empty client with a floor, same run), ``render_ratio_to_empty``, ``steps_ratio_to_empty``, ``config``.
"""

from __future__ import annotations

import argparse

from rtg._cli._common import add_json_argument, emit


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.description = __doc__
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.add_argument("--scenes", type=int, default=5, help="seeded resets timed (default 5)")
    parser.add_argument("--frames", type=int, default=10, help="frames rendered per scene (default 10)")
    parser.add_argument("--steps", type=int, default=480, help="physics steps timed per scene (default 480)")
    parser.add_argument("--objects", type=int, default=4, help="objects per scene (default 4)")
    parser.add_argument("--split", default="test", help="object split (default test)")
    parser.add_argument("--seed", type=int, default=0)
    add_json_argument(parser)


def run(args: argparse.Namespace) -> int:
    from rtg.bench.sim import SimBenchConfig, run_sim_benchmark

    cfg = SimBenchConfig(
        scenes=args.scenes, frames=args.frames, steps=args.steps, num_objects=args.objects,
        object_split=args.split, seed=args.seed,
    )
    emit(run_sim_benchmark(cfg), args.json)
    return 0
