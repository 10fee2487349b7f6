"""``rtg evaluate-net --model CKPT --data F.h5 [--split val] --json PATH``.

JSON keys: accuracy, precision, recall, auc, baseline_accuracy (all-negative), loss, confusion
([[tn, fp], [fn, tp]] at p > 0.5), n, positive_rate, split, subset, label_field, checkpoint, data, roc_png.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from rtg._cli._config_args import Opt, add_config_arguments, kwargs_from_args
from rtg.jsonio import write_json


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from rtg.grasp_net.evaluate import SUBSETS, evaluate_checkpoint
    from rtg.grasp_net.format import LABEL_FIELDS

    parser.description = __doc__
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    add_config_arguments(parser, evaluate_checkpoint, {
        "checkpoint": "--model", "data": None, "subset": Opt("--split", choices=SUBSETS), "split": "--split-name",
        "label_field": Opt("--label", choices=LABEL_FIELDS), "batch_size": None,
    })
    parser.add_argument("--json", metavar="PATH", required=True, help="write the metrics as JSON to PATH")
    parser.add_argument("--roc", metavar="PNG", default=None, help="ROC plot (default: next to --json)")


def run(args: argparse.Namespace) -> int:
    from rtg.grasp_net.evaluate import evaluate_checkpoint

    out = Path(args.json)
    roc = Path(args.roc) if args.roc else out.with_name(out.stem + "_roc.png")
    res = evaluate_checkpoint(**kwargs_from_args(evaluate_checkpoint, args), roc_png=roc)
    d = res.to_dict()
    d["roc_png"] = str(roc)
    write_json(d, out)
    print(f"accuracy {res.accuracy:.4f} (all-negative {res.baseline_accuracy:.4f}) precision {res.precision:.4f} "
          f"recall {res.recall:.4f} AUC {res.auc:.4f} on {res.n} ({res.split}/{res.subset})")
    return 0
