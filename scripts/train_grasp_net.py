"""Train the GQ-CNN: the same as ``rtg train`` (thin wrapper for the documented training command)."""

from __future__ import annotations

import sys

from rtg.cli import main

if __name__ == "__main__":
    raise SystemExit(main(["train", *sys.argv[1:]]))
