"""``rtg demo``: one full reach-to-grasp episode with the shipped GQ-CNN; prints the stage results and
writes the episode's video and report (``<out>/episode_<seed>.mp4``, ``<out>/report.json``)."""

from __future__ import annotations

import argparse
from pathlib import Path


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--split", default="test", help="object split (default test)")
    parser.add_argument("--objects", type=int, default=3, help="objects on the table (default 3)")
    parser.add_argument("--query", default="color", help="color | color=<name> | largest | smallest | nearest")
    parser.add_argument("--search", default="ucb", help="ucb | ei | random | cem (default ucb)")
    parser.add_argument("--model", default=None, help="GQ-CNN checkpoint (default: the shipped one)")
    parser.add_argument("--out", default="out/demo", help="output folder (default out/demo)")
    parser.add_argument("--no-video", action="store_true", help="skip the video (faster)")


def run(args: argparse.Namespace) -> int:
    from rtg.jsonio import write_json
    from rtg.pipeline import EpisodeConfig, run_episode
    from rtg.planning import PlannerConfig
    from rtg.sim import SimConfig

    out = Path(args.out)
    cfg = EpisodeConfig(seed=args.seed, query=args.query, video_dir=None if args.no_video else str(out),
                        sim=SimConfig(num_objects=args.objects, object_split=args.split),
                        planner=PlannerConfig(search=args.search, model=args.model))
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
