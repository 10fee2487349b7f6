"""Run reach-to-grasp episodes and print the per-component table: the same as ``rtg episodes``.

A copyable starting point for your own evaluation script, e.g.::

    python scripts/run_episodes.py --n 48 --split test --seed 0 --search ucb,random --json out/episodes.json
"""

from __future__ import annotations

import sys

from rtg.cli import main

if __name__ == "__main__":
    raise SystemExit(main(["episodes", *sys.argv[1:]]))
