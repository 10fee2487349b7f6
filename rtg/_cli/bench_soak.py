"""``rtg bench soak``: many episodes in one process (no crash, no growth of memory or PyBullet clients).

JSON keys: ``checkpoints`` (per checkpoint: ``episodes``, ``rss_mb``, ``peak_rss_mb``, ``open_fds``,
``connected_pybullet_clients``, ``seconds``), ``rss_growth_mb`` (last − first checkpoint), ``crashes``
(episodes whose ``run_episode`` raised instead of reporting a failed stage), ``grasped``,
``seconds_per_episode``, ``config``.
"""

from __future__ import annotations

import argparse

from rtg._cli._common import add_json_argument, emit


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.description = __doc__
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.add_argument("--n", type=int, default=200, help="episodes (default 200)")
    parser.add_argument("--checkpoints", default="50,200", help="episode counts to record memory at (default 50,200)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--budget", type=int, default=20, help="grasp-search budget (default 20)")
    parser.add_argument("--objects", type=int, default=3)
    add_json_argument(parser)


def run(args: argparse.Namespace) -> int:
    from rtg.bench.soak import SoakConfig, run_soak

    cps = tuple(int(c) for c in args.checkpoints.split(","))
    emit(run_soak(SoakConfig(n=args.n, checkpoints=cps, seed=args.seed, budget=args.budget,
                             num_objects=args.objects)), args.json)
    return 0
