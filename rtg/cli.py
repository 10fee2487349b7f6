"""The ``rtg`` command.

A thin dispatcher: every leaf subcommand lives in its own module under :mod:`rtg._cli` and exposes

* ``add_arguments(parser: argparse.ArgumentParser) -> None`` — declares its options, and
* ``run(args: argparse.Namespace) -> int`` — parses them into the library's config dataclasses, calls the
  library and returns the exit status.

The table below is the one place that lists subcommands, so ``rtg --help`` works without importing torch
or PyBullet. The options of most subcommands are built from the library's config dataclasses
(:mod:`rtg._cli._config_args`), so ``rtg <command> --help`` shows each default as the config holds it.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence
from dataclasses import dataclass

from rtg.errors import RtgError

__all__ = ["main", "COMMANDS"]


@dataclass(frozen=True)
class Command:
    """One leaf subcommand: its words on the command line, a one-line help, and its module."""

    words: tuple[str, ...]
    help: str
    module: str


COMMANDS: tuple[Command, ...] = (
    Command(("demo",), "one full reach-to-grasp episode with the shipped model: report + video", "demo"),
    Command(("render",), "render one seeded scene to PNG (rgb, depth, segmentation)", "render"),
    Command(("dataset", "generate"), "generate a Dex-Net-format HDF5 grasp dataset in simulation", "dataset_generate"),
    Command(("dataset", "import-dexnet"), "Dex-Net tensor folder -> HDF5", "dataset_import"),
    Command(("dataset", "export-dexnet"), "HDF5 -> Dex-Net 2.0 or 4.0 tensor folder (--layout)", "dataset_export"),
    Command(("dataset", "check"), "fields, shapes, NaN/Inf, label balance of an HDF5 dataset", "dataset_check"),
    Command(("train",), "train a GQ-CNN from an HDF5 dataset (SGD with momentum)", "train"),
    Command(("evaluate-net",), "accuracy / precision / recall / AUC of a checkpoint on a dataset", "evaluate_net"),
    Command(("plan",), "plan a grasp on a user's own depth image", "plan"),
    Command(("episodes",), "run N reach-to-grasp episodes and report per-component success", "episodes"),
    Command(("bench", "sim"), "benchmark the simulator: render ms/frame, steps/s, reset time", "bench_sim"),
    Command(("bench", "detect"), "benchmark object discovery on seeded scenes", "bench_detect"),
    Command(("bench", "bo"), "the seed paper's grasp-search benchmark (trials to 20/10/5 %)", "bench_bo"),
    Command(("bench", "bo-functions"), "search methods on standard test functions: simple regret vs peers",
            "bench_bo_functions"),
    Command(("bench", "bo-physics"), "the grasp-search benchmark's quality against the hand's close-and-lift", "bench_bo_physics"),
    Command(("bench", "bo-barrett-physics"), "the Barrett benchmark's metric against the hand's close, lift and hold",
            "bench_bo_barrett_physics"),
    Command(("bench", "trajectory"), "compare trajectory generators and optimisers", "bench_trajectory"),
    Command(("bench", "net"), "GQ-CNN speed against the machine's conv FLOP/s limit", "bench_net"),
    Command(("bench", "dataset"), "dataset generation throughput and label sanity", "bench_dataset"),
    Command(("bench", "stream"), "training/evaluation samples/s and memory streaming HDF5 files (larger than RAM)", "bench_stream"),
    Command(("bench", "plan"), "seconds from files to grasp (rtg plan) on 640x480 scenes", "bench_plan"),
    Command(("bench", "pipeline-search"), "search methods on the pipeline's objective (GQ-CNN quality in the mask) "
            "against a dense optimum", "bench_pipeline_search"),
    Command(("bench", "soak"), "many episodes in one process: memory and PyBullet clients", "bench_soak"),
)


def _top_help() -> str:
    lines = ["usage: rtg <command> [options]", "", "rtg: robotic reach-to-grasp learning", "", "commands:"]
    width = max(len(" ".join(c.words)) for c in COMMANDS)
    for c in COMMANDS:
        lines.append(f"  {' '.join(c.words):<{width}}  {c.help}")
    lines += ["", "Run 'rtg <command> --help' for the options of one command."]
    return "\n".join(lines)


def _find(argv: Sequence[str]) -> tuple[Command | None, list[str]]:
    for c in sorted(COMMANDS, key=lambda c: -len(c.words)):
        n = len(c.words)
        if tuple(argv[:n]) == c.words:
            return c, list(argv[n:])
    return None, list(argv)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the console script; returns the exit status."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ("-h", "--help", "help"):
        print(_top_help())
        return 0
    if argv[0] == "--version":
        from rtg import __version__

        print(f"rtg {__version__}")
        return 0
    cmd, rest = _find(argv)
    if cmd is None:
        groups = sorted({c.words[0] for c in COMMANDS if len(c.words) > 1})
        if argv[0] in groups:
            subs = [c.words[1] for c in COMMANDS if c.words[0] == argv[0]]
            print(f"rtg {argv[0]}: choose one of: {', '.join(subs)}", file=sys.stderr)
        else:
            print(f"rtg: unknown command {argv[0]!r}; run 'rtg --help'", file=sys.stderr)
        return 2
    name = " ".join(cmd.words)
    module = importlib.import_module(f"rtg._cli.{cmd.module}")
    parser = argparse.ArgumentParser(prog=f"rtg {name}", description=cmd.help)
    module.add_arguments(parser)
    args = parser.parse_args(rest)
    try:
        return int(module.run(args) or 0)
    except RtgError as exc:
        print(f"rtg {name}: error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"rtg {name}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
