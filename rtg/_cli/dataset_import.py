"""``rtg dataset import-dexnet DIR --out F.h5``: a Dex-Net 2.0 tensor folder → rtg's HDF5 file."""

from __future__ import annotations

import argparse


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("folder", help="Dex-Net 2.0 tensor folder (config.json, tensors/, splits/) or a flat one")
    parser.add_argument("--out", required=True, help="HDF5 file to write")
    parser.add_argument("--overwrite", action="store_true", help="replace --out if it exists")
    parser.add_argument("--compression", choices=["gzip", "lzf", "none"], default="gzip")


def run(args: argparse.Namespace) -> int:
    from rtg.grasp_net.dexnet_io import import_dexnet

    compression = None if args.compression == "none" else args.compression
    n = import_dexnet(args.folder, args.out, overwrite=args.overwrite, compression=compression)
    print(f"imported {n} datapoints into {args.out}")
    return 0
