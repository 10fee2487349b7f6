"""``rtg dataset check F.h5 [--json PATH]``: fields, shapes, NaN/Inf, label balance per split, object count.

JSON keys: ``path``, ``num_rows``, ``num_objects``, ``num_poses``, ``num_images``, ``attrs``, ``fields``
(``{name: {shape, dtype, nan, inf}}``), ``labels`` (``{field: {n, positives, positive_rate}}``), ``splits``
(``{name: {train: {...}, val: {...}}}`` for robust_ferrari_canny > metric_thresh). Exit status 1 when a field
holds NaN/Inf.
"""

from __future__ import annotations

import argparse

from rtg.jsonio import write_json


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.description = __doc__
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.add_argument("h5", help="rtg HDF5 grasp dataset")
    parser.add_argument("--json", metavar="PATH", help="write the report as JSON")


def run(args: argparse.Namespace) -> int:
    from rtg.grasp_net.check import dataset_report

    rep = dataset_report(args.h5)
    if args.json:
        write_json(rep, args.json)
    counts = ", ".join(f"{rep['num_' + k]} {k}" if rep["num_" + k] is not None else f"{k} unlabelled"
                       for k in ("objects", "poses", "images"))
    print(f"{rep['path']}: {rep['num_rows']} datapoints, {counts}"
          + (f"; split used: {rep['split_used']}" if rep["split_used"] else ""))
    bad = 0
    for name, f in rep["fields"].items():
        print(f"  {name:<22} {str(tuple(f['shape'])):<20} {f['dtype']:<8} NaN {f['nan']}  Inf {f['inf']}")
        bad += f["nan"] + f["inf"]
    for name, b in rep["labels"].items():
        print(f"  label {name:<22} positive rate {b['positive_rate']:.3f} ({b['positives']}/{b['n']})")
    for name, s in rep["splits"].items():
        print(f"  split {name:<12} train {s['train']['n']} (pos {s['train']['positive_rate']:.3f})  "
              f"val {s['val']['n']} (pos {s['val']['positive_rate']:.3f})")
    return 1 if bad else 0
