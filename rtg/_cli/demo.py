"""``rtg demo``: one full reach-to-grasp episode with the shipped GQ-CNN; prints the stage results and
writes the episode's video and report (``<out>/episode_<seed>.mp4``, ``<out>/report.json``)."""

from __future__ import annotations

import argparse
from pathlib import Path

from rtg._cli._config_args import Opt, add_config_arguments, config_from_args


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from rtg.bo_search.grasp_search import SEARCH_METHODS
    from rtg.pipeline import EpisodeConfig
    from rtg.sim.config import SPLITS

    add_config_arguments(parser, EpisodeConfig, {
        "seed": None, "sim.object_split": Opt("--split", choices=SPLITS), "sim.num_objects": "--objects",
        "query": None, "planner.search": Opt("--search", choices=SEARCH_METHODS),
        "planner.model": Opt("--model", metavar="CKPT"),
    })
    parser.add_argument("--out", default="out/demo", help="output folder (default: out/demo)")
    parser.add_argument("--no-video", action="store_true", help="skip the video (faster)")


def run(args: argparse.Namespace) -> int:
    from rtg.jsonio import write_json
    from rtg.pipeline import EpisodeConfig, run_episode

    out = Path(args.out)
    cfg = config_from_args(EpisodeConfig, args, video_dir=None if args.no_video else str(out))
    r = run_episode(cfg)
    rec = r.to_dict()
    write_json(rec, out / "report.json")
    target = r.target or {}
    print(f"episode seed {r.seed}: {r.num_objects} objects, asked for {r.query!r} "
          f"(target: {target.get('name', '-')}, {target.get('color', '-')})")
    for stage, label in (("discovered", "object discovery"), ("reached", "robot reaching"),
                         ("grasped", "robot grasping")):
        state = "success" if getattr(r, stage) else ("FAILED" if r.attempted[stage] else "not attempted")
        print(f"  {label:<17} {state}")
    if r.grasp is not None:
        u, v, z, th = r.grasp
        print(f"  planned grasp u={u:.1f} v={v:.1f} z={z:.3f} m theta={th:.2f} rad, "
              f"predicted quality {r.quality:.3f} after {r.quality_evaluations} evaluations")
    if r.reason:
        print(f"  reason: {r.reason}")
    print("  seconds: " + ", ".join(f"{k} {v:.2f}" for k, v in r.timings.items()))
    if r.video:
        print(f"wrote {r.video}")
    print(f"wrote {out / 'report.json'}")
    return 0
