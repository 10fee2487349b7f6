"""Write the shipped synthetic reaching demonstrations to data/demos/ (see rtg.trajectory.demos).

Usage: python scripts/make_demos.py [--n 10] [--seed 0] [--out data/demos]
"""

from __future__ import annotations

import argparse
from pathlib import Path

from rtg.trajectory.demos import synthesize_demos, write_demo_csv


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=10)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=Path(__file__).resolve().parents[1] / "data" / "demos")
    args = parser.parse_args()
    for i, (t, x) in enumerate(synthesize_demos(args.n, args.seed)):
        write_demo_csv(args.out / f"reach_{i:02d}.csv", t, x)
    print(f"wrote {args.n} demonstrations to {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
