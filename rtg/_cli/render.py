"""``rtg render``: build one seeded scene and write its RGB, depth and segmentation as PNG files."""

from __future__ import annotations

import argparse
from pathlib import Path

from rtg._cli._config_args import Opt, add_config_arguments, config_from_args


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from rtg.sim.config import SCENES, SPLITS, SimConfig

    parser.add_argument("--seed", type=int, default=0, help="scene seed (default: 0)")
    add_config_arguments(parser, SimConfig, {
        "num_objects": Opt("--objects", default=4), "object_split": Opt("--split", choices=SPLITS),
        "scene": Opt(choices=SCENES),
    })
    parser.add_argument("--out", default="out/render", help="output folder (default: out/render)")


def run(args: argparse.Namespace) -> int:
    from rtg.sim import SimConfig, World
    from rtg.sim.render import save_observation

    with World(config_from_args(SimConfig, args)) as world:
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
