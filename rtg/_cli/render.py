"""``rtg render``: build one seeded scene and write its RGB, depth and segmentation as PNG files."""

from __future__ import annotations

import argparse
from pathlib import Path


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--objects", type=int, default=4, help="objects on the table (default 4)")
    parser.add_argument("--split", default="test", help="train | test | primitives (default test)")
    parser.add_argument("--out", default="out/render", help="output folder (default out/render)")
    from rtg.sim.config import SCENES

    parser.add_argument("--scene", default=SCENES[0], choices=SCENES,
                        help=f"scene kind (default {SCENES[0]}; realistic: drawn camera, table, furniture, noise)")


def run(args: argparse.Namespace) -> int:
    from rtg.sim import SimConfig, World
    from rtg.sim.render import save_observation

    with World(SimConfig(num_objects=args.objects, object_split=args.split, scene=args.scene)) as world:
        obs = world.reset(seed=args.seed)
    paths = save_observation(obs, Path(args.out))
    for o in obs.objects:
        print(f"object {o.id}: {o.name} ({o.color})")
    if args.scene != "tabletop":
        print("conditions: " + ", ".join(f"{k}={v:.3g}" if isinstance(v, float) else f"{k}={v}"
                                         for k, v in obs.conditions.items()))
    for p in paths:
        print(f"wrote {p}")
    return 0
