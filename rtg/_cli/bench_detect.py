"""``rtg bench detect``: object discovery on seeded World scenes, GrabCut against depth seeding alone.

JSON keys (``--json PATH``): ``config``; ``results`` with one entry per variant (``grabcut``: the detector;
``depth_seed``: depth seeding without GrabCut; ``grabcut_depth_only``: no colour image), each holding
``preferred_discovery_rate`` (the queried object's selected detection has IoU >= 0.5), ``preferred_by_kind``,
``mean_iou`` (Hungarian-matched objects), ``mean_gt_iou`` (every visible object, missed = 0),
``object_recall_at_iou``, ``overlap_precision``/``overlap_recall``/``overlap_f``/``overlap_f_at_75`` and
``boundary_f`` (OSD/OCID protocol), ``false_positives``, ``ms_per_image`` and ``ms_per_object`` (process CPU
time of ``discover``, one OpenCV thread), ``wall_ms_per_image``, counts and the first failures;
``grabcut_gain_mean_iou`` / ``grabcut_gain_mean_gt_iou`` (grabcut minus depth_seed); ``skipped_seeds``
(scene seeds the World could not build); ``scenes`` (seed, objects, colours of each scene; with
``--scene realistic`` also its drawn ``conditions`` and ``bins``); with ``--scene realistic``, ``breakdown``:
per variant, per condition (``camera_tilt`` 0-20/20-40/40-60 degrees, ``noise`` on/off, ``robot_in_view``
yes/no), the preferred-object rate, mean IoU, recall, false positives, exceptions and counts.
"""

from __future__ import annotations

import argparse

from rtg._cli._common import add_json_argument, write_json
from rtg._cli._config_args import Opt, add_config_arguments, config_from_args
from rtg.jsonio import dumps

__all__ = ["add_arguments", "run"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from rtg.bench.detect import DetectBenchConfig
    from rtg.sim.config import SCENES, SPLITS

    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.epilog = __doc__.split("\n\n", 1)[1]  # the JSON keys
    add_config_arguments(parser, DetectBenchConfig, {
        "scenes": None, "split": Opt(choices=SPLITS), "seed": None, "min_objects": None, "max_objects": None,
        "depth_noise_std": Opt("--depth-noise", metavar="M"), "depth_only": None, "scene": Opt(choices=SCENES),
    })
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--real", default=None, metavar="DIR",
                        help="instead: recorded frames in DIR (NAME-color.png, NAME-depth.png in mm, "
                             "camera_params.json, README with counts by eye), e.g. ../shared/real/tabletop-realsense")
    add_json_argument(parser)


def run(args: argparse.Namespace) -> int:
    from rtg.bench.detect import DetectBenchConfig, run_detect_benchmark, run_real_frames

    if getattr(args, "real", None):
        real = run_real_frames(args.real, seed=config_from_args(DetectBenchConfig, args).seed)
        for f in real["frames"]:
            err = f"  {f['error']}" if f["error"] else ""
            print(f"{f['frame']}: found {f['found']}, by eye {f['by_eye']}, within {f['within']}, "
                  f"table {f['table_found']}, {f.get('ms', float('nan')):.0f} ms{err}")
        print(f"within max(1, 20 %) of the count by eye: {real['within']} of {real['n_frames']}; "
              f"exceptions: {real['errors']}")
        if args.json:
            write_json(real, args.json)
        return 0

    cfg = config_from_args(DetectBenchConfig, args)
    report = run_detect_benchmark(cfg, progress=not args.no_progress)
    keys = ("preferred_discovery_rate", "mean_iou", "mean_gt_iou", "overlap_f", "boundary_f", "ms_per_image",
            "ms_per_object", "n_images", "n_objects")
    summary = {v: {k: r[k] for k in keys} for v, r in report["results"].items()}
    summary["grabcut_gain_mean_iou"] = report["grabcut_gain_mean_iou"]
    print(dumps(summary))
    if args.json:
        write_json(report, args.json)
    return 0
