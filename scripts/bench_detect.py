"""Thin wrapper: ``python scripts/bench_detect.py --scenes 100 --split test --seed 0 --json out.json``
is ``rtg bench detect ...``."""

from __future__ import annotations

import sys

from rtg.cli import main

if __name__ == "__main__":
    raise SystemExit(main(["bench", "detect", *sys.argv[1:]]))
