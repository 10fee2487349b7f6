"""``rtg bench plan``: seconds from files to grasp (``rtg plan``) on 640×480 World scenes.

Each scene is planned ``--repeats`` times per search and its fastest plan counts (the plans are identical).
JSON keys: ``searches`` ({search: median seconds per stage: ``load``, ``validate``, ``discover``, ``select``,
``view`` (top-down view only), ``search``, ``pose``, ``total``}), ``total_all_repeats`` (per search, the median
total over every plan, repeats included), ``deterministic`` (every repeat found the same grasp),
``model_load_seconds`` (torch import +
checkpoint load, paid once per process), ``grasps_found`` and ``top_down_views`` (scenes with a grasp, and
scenes planned in the virtual top-down view, per search), ``quality`` (per search: the network's quality of
the grasp found, ``mean`` and ``per_scene``), ``config``.
"""

from __future__ import annotations

import argparse

from rtg._cli._common import add_json_argument, emit, write_json
from rtg._cli._config_args import Opt, add_config_arguments, kwargs_from_args


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from rtg.bench.plan import run_plan_benchmark

    parser.description = __doc__
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    from rtg.sim.config import SCENES

    add_config_arguments(parser, run_plan_benchmark, {"scenes": None, "searches": None, "budget": None, "seed": None,
                                                      "scene": Opt(choices=SCENES), "repeats": None})
    parser.add_argument("--real", default=None, metavar="DIR",
                        help="instead: every object of the recorded frames in DIR (NAME-color.png, NAME-depth.png "
                             "in mm, camera_params.json) planned on alone, a workspace around it "
                             "(rtg.bench.plan.run_real_plan_benchmark; --searches' first method, --budget, --seed), "
                             "e.g. ../shared/real/tabletop-realsense")
    add_json_argument(parser)


def run(args: argparse.Namespace) -> int:
    from rtg.bench.plan import run_plan_benchmark, run_real_plan_benchmark

    kwargs = kwargs_from_args(run_plan_benchmark, args)
    if args.real:
        report = run_real_plan_benchmark(args.real, search=kwargs["searches"][0], budget=kwargs["budget"],
                                         seed=kwargs["seed"])
        for r in report["objects"]:
            print(f"{r['frame']} object {r['object']}: target is it {r['target_is_object']}, centre on it "
                  f"{r['centre_on_mask']}, jaws straddle it {r['jaws_straddle']}, quality {r['quality']}, "
                  f"{r['view']} view{'' if r['reason'] is None else ', ' + r['reason']}")
        print(f"{report['n_objects']} objects, {report['planned']} planned: target is the object "
              f"{report['target_is_object']}, centre on it {report['centre_on_mask']}, jaws straddle it "
              f"{report['jaws_straddle']}; narrower than the opening along the jaws "
              f"{report['narrower_than_opening']}, of which straddled {report['straddled_of_narrower']}")
        if args.json:
            write_json(report, args.json)
        return 0
    emit(run_plan_benchmark(**kwargs), args.json)
    return 0
