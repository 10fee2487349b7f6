"""``rtg plan``: plan a grasp on your own depth image (and optional colour image).

Inputs: ``--depth`` a ``.npy`` (float metres) or a 16-bit PNG (millimetres; other units with
``--depth-scale`` metres per unit), missing pixels 0 or NaN; ``--color`` a PNG/JPG registered to the depth
image; ``--intrinsics`` a JSON 3x3 matrix (list of lists or {"K": ...}), a Dex-Net/autolab ``.intr`` file,
or "fx,fy,cx,cy". Other cameras than the network's (fx = 525 px at 640x480) are handled by scaling the
network's 96-px crop with the focal length (crop = round(96 * fx / 525) px), so the jaw width in metres is
the same.

JSON keys (printed, and written to ``--json PATH``): ``grasp`` {``u``, ``v`` (pixels, column and row),
``z`` (m, along the optical axis), ``theta`` (rad, jaw-axis image angle in [-pi/2, pi/2)), ``quality``
(GQ-CNN success probability)} or null; ``pose_camera`` {``position`` (3,) m, ``quaternion`` (4,) x y z w}:
the Panda TCP pose in the camera frame (OpenCV axes; +z approach = optical axis, +y jaw axis) or null;
``detection`` {``bbox`` [x0, y0, x1, y1] pixels (x1, y1 exclusive), ``area_px``} or null; ``timings``
{``load`` (reading the files), ``validate``, ``model`` (importing torch, loading the checkpoint),
``discover``, ``select``, ``search``, ``pose``, ``total``: seconds (stages that did not run are absent)};
``reason`` only when there is no grasp.

Exit status: 0 with a grasp or with an explicit "no grasp" result (``reason``); 1 on bad input (one-line
error). ``--out DIR`` writes ``plan.png`` (mask, jaw line, centre and approach marker drawn on the colour
image, or on a false-colour depth image without one) and ``plan.json``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from rtg._cli._common import add_json_argument, write_json
from rtg._cli._config_args import Opt, add_config_arguments, config_from_args, kwargs_from_args
from rtg.bo_search.grasp_search import SEARCH_METHODS
from rtg.errors import ConfigError
from rtg.jsonio import dumps

__all__ = ["add_arguments", "run"]

def add_arguments(parser: argparse.ArgumentParser) -> None:
    from rtg.planning import PlannerConfig, load_inputs
    from rtg.planning.planner import VIEWS

    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.epilog = __doc__.split("\n\n", 1)[1]
    parser.add_argument("--depth", required=True, metavar="D", help="depth image: .npy (metres) or 16-bit PNG")
    add_config_arguments(parser, load_inputs, {"depth_scale": Opt(metavar="S")})
    parser.add_argument("--color", default=None, metavar="C", help="colour image registered to the depth image")
    parser.add_argument("--intrinsics", required=True, metavar="K",
                        help='intrinsics: K.json (3x3 or {"K": ...}), K.intr (autolab) or "fx,fy,cx,cy"')
    parser.add_argument("--query", default="largest", metavar="Q",
                        help="which object: largest | smallest | nearest | color=NAME[,smallest...] "
                             "(default: largest)")
    add_config_arguments(parser, PlannerConfig, {
        "search": Opt(choices=SEARCH_METHODS), "budget": Opt(metavar="N"), "model": Opt(metavar="CKPT"),
        "view": Opt(choices=VIEWS), "max_camera_tilt_deg": Opt(metavar="DEG"),
        "camera_height_range": Opt(metavar="M"),
        "discovery.workspace_px": Opt("--workspace-px", metavar="U,V;U,V;..."),
        "discovery.workspace_box_m": Opt("--workspace-box", metavar="X0,Y0,X1,Y1"),
        "torch_threads": Opt("--threads", metavar="T"),
    })
    parser.add_argument("--seed", type=int, default=0, help="seed of discovery and search (default: 0)")
    parser.add_argument("--out", default=None, metavar="DIR", help="write plan.png and plan.json into DIR")
    add_json_argument(parser)


def run(args: argparse.Namespace) -> int:
    from rtg.detect.query import Query
    from rtg.planning import PlannerConfig, load_inputs, plan_files

    query = Query.parse(args.query, name="--query")
    if args.seed < 0:
        raise ConfigError(f"--seed: expected an int >= 0, found {args.seed}")
    result, images = plan_files(args.depth, args.intrinsics, args.color, **kwargs_from_args(load_inputs, args),
                                query=query, config=config_from_args(PlannerConfig, args), rng=args.seed)
    doc = result.to_dict()
    print(dumps(doc))
    if args.json:
        write_json(doc, args.json)
    if args.out:
        from rtg.planning.draw import save_plan_image

        out = Path(args.out)
        write_json(doc, out / "plan.json")
        save_plan_image(out / "plan.png", result, images.depth, images.color)
    if result.grasp is None:
        print(f"rtg plan: {result.reason}", file=sys.stderr)
    else:
        g = result.grasp
        print(f"rtg plan: grasp at (u={g.u:.1f}, v={g.v:.1f}) px, z={g.z:.3f} m, theta={g.theta:.3f} rad, "
              f"quality {result.quality:.3f} ({result.timings['total']:.2f} s)", file=sys.stderr)
    return 0
