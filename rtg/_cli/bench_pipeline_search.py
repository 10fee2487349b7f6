"""``rtg bench pipeline-search``: the search methods on the pipeline's own objective (the GQ-CNN's quality
inside the target's mask, on simulated test scenes), against a dense reference optimum per scene.

JSON (``--json PATH``, default ``OUT/bench.json``): ``summary.methods[method]`` = ``tries_to_reach`` and
``network_evals_to_reach`` ({fraction: median, q1, q3 (null: among the runs that never reached it), reached,
not_reached}), ``quality_at`` ({budget: median, q1, q3 of best-so-far / q*}), ``curve_median``,
``beats_dense`` (runs whose best exceeds the dense optimum), ``seconds_per_search``; ``summary.dense``
(q*, its seconds, the best uniform point's fraction of q*), ``summary.skipped``, ``config``,
``scenes_run``, ``wall_seconds``; ``episodes_paired`` with ``--paired-episodes``
(:func:`rtg.bench.pipeline_search.paired_episodes`).

Every finished scene is appended to ``OUT/scenes.jsonl``; ``--resume`` continues an interrupted run from it
(finished scenes are skipped; more ``--scenes`` adds scenes), without ``--resume`` it is started afresh.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from rtg._cli._config_args import Opt, add_config_arguments, config_from_args

__all__ = ["add_arguments", "run"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from rtg.bench.pipeline_search import SCENE_KINDS, PipelineSearchConfig
    from rtg.bo_search.grasp_search import SEARCH_METHODS

    parser.description = __doc__
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    add_config_arguments(parser, PipelineSearchConfig, {
        "scenes": None, "objects": None, "scene": Opt(choices=SCENE_KINDS), "methods": Opt(choices=SEARCH_METHODS),
        "repeats": None, "budget": None, "dense": None, "dense_batch": None, "refine_top": None,
        "refine_rounds": None, "refine_samples": None, "budgets": None, "fractions": None, "seed": None,
    })
    parser.add_argument("--out", type=Path, default=Path("bench/pipeline_search"),
                        help="folder of the checkpoint scenes.jsonl and, by default, bench.json "
                             "(default: bench/pipeline_search)")
    parser.add_argument("--json", type=Path, default=None, help="write the result here (default: OUT/bench.json)")
    parser.add_argument("--resume", action="store_true", help="continue from OUT/scenes.jsonl")
    parser.add_argument("--no-progress", "--quiet", dest="no_progress", action="store_true", help="no progress bar")
    parser.add_argument("--paired-episodes", type=Path, default=None, metavar="JSONL",
                        help="also compare two searches on the same episodes: the episodes.jsonl of an "
                             "`rtg episodes --search A,B` run (A, B: the first two of --methods found in it)")


def run(args: argparse.Namespace) -> int:
    from rtg.bench.pipeline_search import PipelineSearchConfig, format_table, run_pipeline_search_benchmark
    from rtg.jsonio import write_json

    cfg = config_from_args(PipelineSearchConfig, args)
    out = run_pipeline_search_benchmark(cfg, args.out, resume=args.resume, progress=not args.no_progress)
    s = out["summary"]
    print(f"{s['scenes_used']} scenes used, {len(s['skipped'])} skipped; evaluations to reach a fraction of the "
          f"dense optimum q*: median [q1, q3] (runs not reached); n.r.: not reached")
    for line in format_table(out):
        print(line)
    if args.paired_episodes is not None:
        import json

        from rtg.bench.pipeline_search import paired_episodes

        found = {json.loads(ln)["search"] for ln in args.paired_episodes.read_text().splitlines() if ln.strip()}
        pair = [m for m in cfg.methods if m in found][:2]
        if len(pair) < 2:
            from rtg.errors import ConfigError

            raise ConfigError(f"--paired-episodes: expected two of {list(cfg.methods)} in {args.paired_episodes}, "
                              f"found {sorted(found)}")
        out["episodes_paired"] = paired_episodes(args.paired_episodes, pair[0], pair[1])
        print(f"episodes, paired: {out['episodes_paired']}")
    write_json(out, args.json or args.out / "bench.json")
    return 0
