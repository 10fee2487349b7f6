"""Thin entry script: the same as ``rtg dataset generate`` (see ``--help``)."""

from __future__ import annotations

import sys

from rtg.cli import main

if __name__ == "__main__":
    sys.exit(main(["dataset", "generate", *sys.argv[1:]]))
