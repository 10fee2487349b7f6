"""``rtg dataset export-dexnet F.h5 --out DIR``: rtg's HDF5 file → a Dex-Net 2.0 tensor folder."""

from __future__ import annotations

import argparse


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("h5", help="rtg HDF5 grasp dataset")
    parser.add_argument("--out", required=True, help="folder to write (config.json, tensors/, splits/)")
    parser.add_argument("--datapoints-per-file", type=int, default=1000)
    parser.add_argument("--overwrite", action="store_true", help="write into an existing non-empty folder")


def run(args: argparse.Namespace) -> int:
    from rtg.grasp_net.dexnet_io import export_dexnet

    n = export_dexnet(args.h5, args.out, datapoints_per_file=args.datapoints_per_file, overwrite=args.overwrite)
    print(f"exported {n} datapoints to {args.out}")
    return 0
