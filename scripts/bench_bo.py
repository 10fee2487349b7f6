"""Thin wrapper: ``python scripts/bench_bo.py [options]`` is ``rtg bench bo [options]``."""

from __future__ import annotations

import sys

from rtg.cli import main

if __name__ == "__main__":
    raise SystemExit(main(["bench", "bo", *sys.argv[1:]]))
