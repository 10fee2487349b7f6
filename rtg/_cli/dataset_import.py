"""``rtg dataset import-dexnet DIR --out F.h5``: a Dex-Net 2.0 tensor folder → rtg's HDF5 file."""

from __future__ import annotations

import argparse

from rtg._cli._config_args import Opt, add_config_arguments, kwargs_from_args


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from rtg.grasp_net.dataset import COMPRESSIONS
    from rtg.grasp_net.dexnet_io import import_dexnet

    parser.add_argument("folder", help="Dex-Net 2.0 tensor folder (config.json, tensors/, splits/) or a flat one")
    parser.add_argument("--out", required=True, help="HDF5 file to write")
    add_config_arguments(parser, import_dexnet, {
        "overwrite": None, "compression": Opt(choices=COMPRESSIONS), "val_fraction": None, "split_seed": None,
        "progress": None,
    })


def run(args: argparse.Namespace) -> int:
    from rtg.grasp_net.dexnet_io import import_dexnet

    n = import_dexnet(args.folder, args.out, **kwargs_from_args(import_dexnet, args))
    print(f"imported {n} datapoints into {args.out}")
    return 0
