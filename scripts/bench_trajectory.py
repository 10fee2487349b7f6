"""Thin wrapper: ``python scripts/bench_trajectory.py ARGS`` is ``rtg bench trajectory ARGS``."""

from __future__ import annotations

import sys

from rtg.cli import main

if __name__ == "__main__":
    raise SystemExit(main(["bench", "trajectory", *sys.argv[1:]]))
