"""``rtg bench dataset``: dataset-generation throughput and label sanity.

Labelled grasps per second per core, rendering included, with 1 and 2 workers on the same shards
(target >= 100 /s/core; scaling efficiency rate(2) / (2 rate(1)), target >= 0.9 — on a shared machine
the 2-worker figure suffers from other jobs, see ``loadavg_*``); positive rate (target 10-50 %); with
``--physics-objects N`` the confusion table of the physics label against the robust-metric label and
their agreement (target >= 80 %).

Each count is timed ``--repeats`` rounds, interleaved; the best round counts (other jobs on a shared
machine only ever slow a round down).

JSON keys: ``grasps``, ``shards``, ``repeats``, ``seconds_all_rounds``, ``seconds`` (best round),
``grasps_per_second``, ``grasps_per_second_per_core``, ``grasps_per_cpu_second`` (per worker count; CPU
time of the jobs, unaffected by other jobs on the machine), ``scaling_efficiency``,
``identical_across_workers``, ``positive_rate``,
``positive_rate_by_source``, ``rows_by_source``, ``ferrari_canny_positive_rate``, ``force_closure_rate``,
``collision_rate``, ``time_fraction``, ``seconds_per_grasp_by_stage``, ``cpu_count``, ``loadavg_before``,
``loadavg_after``, ``config``, and ``physics`` (``grasps``, ``confusion``, ``agreement``,
``physics_positive_rate``, ``metric_positive_rate``, ``seconds``, ``seconds_per_grasp_physics``, ``config``).
"""

from __future__ import annotations

import argparse

from rtg._cli._common import add_json_argument, emit
from rtg.grasp.types import NORMAL_MODELS


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.description = __doc__
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.add_argument("--split", default="train", choices=("train", "test", "primitives"))
    parser.add_argument("--objects", type=int, default=8, help="objects (shards) timed (default 8)")
    parser.add_argument("--poses", type=int, default=2, help="stable poses per object (default 2)")
    parser.add_argument("--cameras", type=int, default=1, help="cameras per pose (default 1)")
    parser.add_argument("--grasps-per-image", type=int, default=60)
    parser.add_argument("--physics-objects", type=int, default=0,
                        help="objects of a separate physics-label run for the confusion table (default 0 = off)")
    parser.add_argument("--physics-grasps-per-image", type=int, default=20)
    parser.add_argument("--repeats", type=int, default=3, help="timed rounds; the best of each counts (default 3)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--normal-model", choices=NORMAL_MODELS, default="patch",
                        help="contact normals of the metric labels (default patch; see rtg dataset generate)")
    add_json_argument(parser)


def run(args: argparse.Namespace) -> int:
    from rtg.bench.dataset import DatasetBenchConfig, run_dataset_benchmark
    from rtg.grasp_net.generate import GenerateConfig

    gen = GenerateConfig(split=args.split, num_objects=args.objects, poses_per_object=args.poses,
                         cameras_per_pose=args.cameras, grasps_per_image=args.grasps_per_image, seed=args.seed,
                         normal_model=args.normal_model)
    cfg = DatasetBenchConfig(generate=gen, physics_objects=args.physics_objects,
                             physics_grasps_per_image=args.physics_grasps_per_image, repeats=args.repeats)
    emit(run_dataset_benchmark(cfg), args.json)
    return 0
