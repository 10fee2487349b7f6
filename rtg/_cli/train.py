"""``rtg train --data F.h5 --out RUN``: train a GQ-CNN (SGD + momentum), resumable.

The defaults are the shipped model's recipe (``data/models/gqcnn-cpu.pt``). Writes RUN/checkpoint_last.pt
(every epoch), RUN/metrics.csv, RUN/training_curves.png and, when done, RUN/model_final.pt and RUN/report.json
(keys: data, config, normalization, train_rows, val_rows, final, history; each history row: epoch, lr,
train_/val_ loss, accuracy, precision, recall, auc, baseline_accuracy, seconds).
"""

from __future__ import annotations

import argparse

from rtg._cli._config_args import Opt, add_config_arguments, config_from_args


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from rtg.grasp_net.format import LABEL_FIELDS, SPLIT_NAMES
    from rtg.grasp_net.models import ARCHITECTURES
    from rtg.grasp_net.train import DEVICES, TrainConfig

    parser.description = __doc__
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.add_argument("--data", required=True, help="HDF5 grasp dataset")
    parser.add_argument("--out", required=True, help="run folder")
    add_config_arguments(parser, TrainConfig, {
        "arch": Opt(choices=sorted(ARCHITECTURES)),
        "epochs": None, "batch_size": None, "lr": None, "lr_decay": None, "momentum": None, "weight_decay": None,
        "seed": None,
        "device": Opt(choices=DEVICES),
        "split": Opt(choices=SPLIT_NAMES),
        "label_field": Opt("--label", choices=LABEL_FIELDS),
        "augment": None, "augment_scale_z": None, "class_weighting": None, "num_workers": None,
        "eval_batch_size": None,
    })
    parser.add_argument("--resume", action="store_true", help="continue RUN from its last checkpoint")


def run(args: argparse.Namespace) -> int:
    from rtg.grasp_net.train import TrainConfig, train_model

    res = train_model(args.data, args.out, config_from_args(TrainConfig, args), resume=args.resume)
    f = res.final
    print(f"{res.final_checkpoint}: val accuracy {f['val_accuracy']:.4f} "
          f"(all-negative {f['val_baseline_accuracy']:.4f}), AUC {f['val_auc']:.4f}")
    return 0
