#!/usr/bin/env python
"""Regenerate the six primitive objects into ``data/objects/primitives`` (or ``--out DIR``).

Thin wrapper around :func:`rtg.sim.primitives.generate_primitives`; the output is deterministic.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from rtg.sim.primitives import PRIMITIVE_NAMES, generate_primitives


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", type=Path, default=None, help="target folder (default data/objects/primitives)")
    parser.add_argument("--names", nargs="+", choices=PRIMITIVE_NAMES, default=list(PRIMITIVE_NAMES))
    args = parser.parse_args(argv)
    for name, path in generate_primitives(args.out, tuple(args.names)).items():
        print(f"{name}: {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
