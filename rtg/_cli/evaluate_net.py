"""``rtg evaluate-net --model CKPT --data F.h5 [--split val] --json PATH``.

JSON keys: accuracy, precision, recall, auc, baseline_accuracy (all-negative), loss, confusion
([[tn, fp], [fn, tp]] at p > 0.5), n, positive_rate, split, subset, label_field, checkpoint, data, roc_png.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from rtg.jsonio import write_json


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.description = __doc__
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.add_argument("--model", required=True, help="checkpoint file or training run folder")
    parser.add_argument("--data", required=True, help="HDF5 grasp dataset")
    parser.add_argument("--split", choices=["val", "train", "all"], default="val", help="part of the split")
    parser.add_argument("--split-name", default=None, help="stored split (default: the model's training split)")
    parser.add_argument("--label", dest="label_field", default=None)
    parser.add_argument("--json", metavar="PATH", required=True)
    parser.add_argument("--roc", metavar="PNG", default=None, help="ROC plot (default: next to --json)")


def run(args: argparse.Namespace) -> int:
    from rtg.grasp_net.evaluate import evaluate_checkpoint

    out = Path(args.json)
    out.parent.mkdir(parents=True, exist_ok=True)
    roc = Path(args.roc) if args.roc else out.with_name(out.stem + "_roc.png")
    res = evaluate_checkpoint(args.model, args.data, split=args.split_name, subset=args.split,
                              label_field=args.label_field, roc_png=roc)
    d = res.to_dict()
    d["roc_png"] = str(roc)
    write_json(d, out)
    print(f"accuracy {res.accuracy:.4f} (all-negative {res.baseline_accuracy:.4f}) precision {res.precision:.4f} "
          f"recall {res.recall:.4f} AUC {res.auc:.4f} on {res.n} ({res.split}/{res.subset})")
    return 0
