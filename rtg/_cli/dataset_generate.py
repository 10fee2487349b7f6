"""``rtg dataset generate``: a Dex-Net-format HDF5 grasp dataset generated in simulation.

One shard per object: stable poses (dropped and settled), random Dex-Net cameras (0.65–0.75 m, 0–20° tilt),
random + antipodal grasps on the object's mask, wrench-space labels (and ``grasp_success`` with
``--physics``). Interrupt it at any time: ``--resume`` continues after the last committed shard.

JSON keys (``--json PATH``): ``path``, ``num_rows``, ``shards_total``, ``shards_written``, ``shards_skipped``,
``wall_seconds``, ``positive_rate`` (robust ε > 0.002, whole file), ``timings`` (seconds per stage),
``counts``, ``complete``, ``config``, ``workers``, ``backend``.
"""

from __future__ import annotations

import argparse
import math

from rtg._cli._common import add_json_argument, emit
from rtg.grasp.types import NORMAL_MODELS


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.description = __doc__
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.add_argument("--out", required=True, help="output .h5 file")
    parser.add_argument("--split", default="train", choices=("train", "test", "primitives"))
    parser.add_argument("--objects", type=int, default=None, help="first N objects of the shuffled split (default all)")
    parser.add_argument("--poses", type=int, default=3, help="stable poses per object (default 3)")
    parser.add_argument("--cameras", type=int, default=1, help="cameras per stable pose (default 1)")
    grp = parser.add_mutually_exclusive_group()
    grp.add_argument("--grasps-per-image", type=int, default=None, help="grasps per rendered image (default 100)")
    grp.add_argument("--grasps-per-object", type=int, default=None,
                     help="grasps per object, spread over its poses x cameras (rounded up per image)")
    parser.add_argument("--random-fraction", type=float, default=0.25,
                        help="share of uniformly random grasps in the mask (rest antipodal; default 0.25)")
    parser.add_argument("--depth-noise", type=float, default=0.0, help="depth noise std, metres (default 0)")
    parser.add_argument("--physics", action="store_true", help="also compute grasp_success with a floating Panda hand")
    parser.add_argument("--normal-model", choices=NORMAL_MODELS, default="patch",
                        help="contact normals for the labels: 'patch' (default, the shipped dataset's), 'pad' "
                             "(a flat pad touching an edge, tip or tangent point inside it pushes along its own "
                             "normal) or 'crease' ('pad' at edges and tips only)")
    parser.add_argument("--workers", type=int, default=1)
    parser.add_argument("--backend", default="process", choices=("process", "ray"))
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--resume", action="store_true", help="continue an interrupted file")
    parser.add_argument("--overwrite", action="store_true", help="replace an existing file")
    parser.add_argument("--max-shards", type=int, default=None, help="stop after this many shards (resumable)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    add_json_argument(parser)


def run(args: argparse.Namespace) -> int:
    from rtg.grasp_net.generate import GenerateConfig, generate_dataset

    per_image = 100 if args.grasps_per_image is None else args.grasps_per_image
    if args.grasps_per_object is not None:
        per_image = max(1, math.ceil(args.grasps_per_object / max(1, args.poses * args.cameras)))
    cfg = GenerateConfig(
        split=args.split, num_objects=args.objects, poses_per_object=args.poses, cameras_per_pose=args.cameras,
        grasps_per_image=per_image, random_fraction=args.random_fraction, seed=args.seed,
        depth_noise_std=args.depth_noise, physics=args.physics, normal_model=args.normal_model,
    )
    summary = generate_dataset(
        cfg, args.out, workers=args.workers, backend=args.backend, resume=args.resume, overwrite=args.overwrite,
        progress=not args.no_progress, max_shards=args.max_shards,
    )
    out = summary.to_json_dict()
    out.update(config=cfg.to_json_dict(), workers=args.workers, backend=args.backend)
    emit(out, args.json)
    return 0
