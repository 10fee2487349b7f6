"""``rtg train --data F.h5 --out RUN``: train a GQ-CNN (SGD + momentum), resumable.

Writes RUN/checkpoint_last.pt (every epoch), RUN/metrics.csv, RUN/training_curves.png and, when done,
RUN/model_final.pt and RUN/report.json (keys: data, config, normalization, train_rows, val_rows, final,
history; each history row: epoch, lr, train_/val_ loss, accuracy, precision, recall, auc, baseline_accuracy,
seconds).
"""

from __future__ import annotations

import argparse


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from rtg.grasp_net.models import ARCHITECTURES

    parser.description = __doc__
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.add_argument("--data", required=True, help="HDF5 grasp dataset")
    parser.add_argument("--out", required=True, help="run folder")
    parser.add_argument("--arch", choices=sorted(ARCHITECTURES), default=None, help="default gqcnn-cpu")
    parser.add_argument("--epochs", type=int, default=None, help="default 20")
    parser.add_argument("--batch-size", type=int, default=None, help="default 64")
    parser.add_argument("--lr", type=float, default=None, help="initial learning rate, default 0.005")
    parser.add_argument("--lr-decay", type=float, default=None, help="per-epoch decay factor, default 0.95")
    parser.add_argument("--weight-decay", type=float, default=None, help="L2, default 5e-4")
    parser.add_argument("--seed", type=int, default=None, help="default 0")
    parser.add_argument("--device", choices=["auto", "cpu", "cuda"], default=None, help="default auto")
    parser.add_argument("--split", choices=["object_wise", "image_wise", "pose_wise"], default=None)
    parser.add_argument("--label", dest="label_field", default=None,
                        help="robust_ferrari_canny (default), ferrari_canny, force_closure, grasp_success")
    parser.add_argument("--no-augment", action="store_true", help="turn Dex-Net augmentation off")
    parser.add_argument("--augment-scale-z", action=argparse.BooleanOptionalAction, default=None,
                        help="the multiplicative depth noise scales the gripper depth z too (default on; "
                             "--no-augment-scale-z: Dex-Net's image-only noise)")
    parser.add_argument("--class-weighting", action="store_true", help="inverse-frequency class weights")
    parser.add_argument("--num-workers", type=int, default=None)
    parser.add_argument("--resume", action="store_true", help="continue RUN from its last checkpoint")


def run(args: argparse.Namespace) -> int:
    from rtg.grasp_net.train import TrainConfig, replace_config, train_model

    cfg = replace_config(
        TrainConfig(),
        arch=args.arch,
        epochs=args.epochs,
        batch_size=args.batch_size,
        lr=args.lr,
        lr_decay=args.lr_decay,
        weight_decay=args.weight_decay,
        seed=args.seed,
        device=args.device,
        split=args.split,
        label_field=args.label_field,
        augment=False if args.no_augment else None,
        augment_scale_z=args.augment_scale_z,
        class_weighting=True if args.class_weighting else None,
        num_workers=args.num_workers,
    )
    res = train_model(args.data, args.out, cfg, resume=args.resume)
    f = res.final
    print(f"{res.final_checkpoint}: val accuracy {f['val_accuracy']:.4f} "
          f"(all-negative {f['val_baseline_accuracy']:.4f}), AUC {f['val_auc']:.4f}")
    return 0
