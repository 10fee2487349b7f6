"""``rtg episodes``: N reach-to-grasp episodes, the per-component table with 95 % Wilson intervals.

Writes ``<out>/episodes.jsonl`` (one record per finished episode, appended as they finish; ``--resume``
continues an interrupted run), ``<out>/report.json`` and ``<out>/report.md``.

JSON keys (``--json PATH``, same as ``report.json``): ``n``; ``counts``, ``rates``, ``wilson95`` (each with
``discovered``, ``reached``, ``grasped``; wilson95 values are [low, high]); ``attempted`` (episodes in which
each stage ran) and ``rates_when_attempted``; ``quality_evaluations_mean``; ``seconds_per_episode``;
``seconds_per_stage``; ``failures`` (count per failed stage); ``by_search`` (the same block per search when
several are compared); ``episodes`` (one record each); ``config``. The top-level block is that of the first
search given.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from rtg._cli._common import add_json_argument, emit


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.description = __doc__
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.add_argument("--n", type=int, default=48, help="number of scenes (default 48)")
    parser.add_argument("--split", default="test", help="object split: train | test | primitives (default test)")
    parser.add_argument("--seed", type=int, default=0, help="episode i uses seed + i (default 0)")
    parser.add_argument("--min-objects", type=int, default=1)
    parser.add_argument("--max-objects", type=int, default=4)
    parser.add_argument("--search", default="ucb",
                        help="ucb | ei | random | cem, or a comma list to compare on the same scenes (default ucb)")
    parser.add_argument("--budget", type=int, default=50, help="quality evaluations per grasp search (default 50)")
    parser.add_argument("--query", default="color",
                        help="color (a random object's colour) | color=<name> | largest | smallest | nearest")
    parser.add_argument("--no-mask", action="store_true", help="search the whole table instead of the target's mask")
    parser.add_argument("--model", default=None, help="GQ-CNN checkpoint (default: the shipped one)")
    parser.add_argument("--workers", type=int, default=1)
    parser.add_argument("--backend", default="process", choices=("process", "ray"))
    parser.add_argument("--video", metavar="DIR", default=None, help="write one video per episode into DIR")
    parser.add_argument("--out", default="out/episodes", help="folder for records and reports (default out/episodes)")
    parser.add_argument("--resume", action="store_true", help="skip episodes already recorded in --out")
    parser.add_argument("--quiet", action="store_true", help="no progress bar, no JSON on stdout")
    add_json_argument(parser)


def run(args: argparse.Namespace) -> int:
    from rtg.pipeline import EpisodeConfig
    from rtg.pipeline.runner import EpisodesConfig, markdown_report, run_episodes
    from rtg.planning import PlannerConfig

    base = EpisodeConfig(query=args.query, use_mask=not args.no_mask, video_dir=args.video,
                         planner=PlannerConfig(budget=args.budget, model=args.model))
    cfg = EpisodesConfig(n=args.n, seed=args.seed, object_split=args.split, min_objects=args.min_objects,
                         max_objects=args.max_objects, searches=tuple(s.strip() for s in args.search.split(",")),
                         base=base)
    report = run_episodes(cfg, Path(args.out), workers=args.workers, backend=args.backend, resume=args.resume,
                          progress=not args.quiet)
    print(markdown_report(report))
    if not args.quiet:
        emit({k: v for k, v in report.items() if k != "episodes"}, None)
    if args.json:
        from rtg.jsonio import write_json

        write_json(report, args.json)
    return 0
