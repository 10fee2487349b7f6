"""One full episode with the shipped model (the same as ``rtg demo``): stage results, video, report."""

from __future__ import annotations

import sys

from rtg.cli import main

if __name__ == "__main__":
    raise SystemExit(main(["demo", *sys.argv[1:]]))
