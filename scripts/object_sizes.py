#!/usr/bin/env python
"""Print (and optionally write as JSON) the size distribution of the object splits, before and after scaling.

Thin wrapper around :func:`rtg.sim.objects.size_report`. JSON keys: ``{split: size_report(split)}``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from rtg.jsonio import write_json
from rtg.sim.objects import SPLITS, size_report


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--splits", nargs="+", choices=SPLITS, default=list(SPLITS))
    parser.add_argument("--json", type=Path, default=None, help="write the report to this JSON file")
    args = parser.parse_args(argv)
    report = {s: size_report(s) for s in args.splits}
    for split, r in report.items():
        print(f"{split}: n={r['n']} scale={r['scale']} (percentiles {r['percentiles']}, cm)")
        for stage in ("native", "scaled"):
            print(f"  {stage}: fraction with graspable width < {100 * r['graspable_width_m']:.0f} cm = "
                  f"{r[stage]['fraction_graspable']:.3f}")
            for key in ("smallest", "median", "largest", "graspable_width"):
                print(f"    {key:>15}: " + " ".join(f"{100 * v:6.2f}" for v in r[stage][key]))
    if args.json is not None:
        write_json(report, args.json)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
