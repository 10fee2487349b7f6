"""``rtg bench soak``: many episodes in one process (no crash, no growth of memory or PyBullet clients).

JSON keys: ``checkpoints`` (per checkpoint: ``episodes``, ``rss_mb``, ``peak_rss_mb``, ``open_fds``,
``connected_pybullet_clients``, ``seconds``), ``rss_growth_mb`` (last − first checkpoint), ``crashes``
(episodes whose ``run_episode`` raised instead of reporting a failed stage), ``grasped``,
``seconds_per_episode``, ``episodes`` (per episode: ``seed``, ``grasped``, and ``crashed`` where it raised:
two runs on the same seeds pair up episode by episode), ``config``.
"""

from __future__ import annotations

import argparse

from rtg._cli._common import add_json_argument, emit
from rtg._cli._config_args import add_config_arguments, config_from_args


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from rtg.bench.soak import SoakConfig

    parser.description = __doc__
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    add_config_arguments(parser, SoakConfig, {
        "n": None, "checkpoints": None, "seed": None, "budget": None, "num_objects": "--objects",
    })
    add_json_argument(parser)


def run(args: argparse.Namespace) -> int:
    from rtg.bench.soak import SoakConfig, run_soak

    emit(run_soak(config_from_args(SoakConfig, args)), args.json)
    return 0
