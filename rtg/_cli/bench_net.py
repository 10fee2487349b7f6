"""``rtg bench net --json PATH``: GQ-CNN inference/training speed against this CPU's plain-conv FLOP/s.

JSON keys: threads, torch, infer_batch, train_batch, conv_limit_gflops, models ({arch: params,
flops_per_grasp, grasps_per_s, inference_gflops, inference_ratio, samples_per_s, train_gflops, train_ratio}),
lrn (fast vs torch LRN: fast_forward_s, torch_forward_s, speedup_forward, fast_fwd_bwd_s, torch_fwd_bwd_s,
speedup_fwd_bwd, conv5x5_forward_s, fast_over_conv, torch_over_conv).
"""

from __future__ import annotations

import argparse

from rtg._cli._config_args import Opt, add_config_arguments, kwargs_from_args
from rtg.jsonio import write_json


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from rtg.bench.net import bench_net
    from rtg.grasp_net.models import ARCHITECTURES

    parser.description = __doc__
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.add_argument("--json", metavar="PATH", required=True, help="write the result as JSON to PATH")
    add_config_arguments(parser, bench_net, {
        "archs": Opt("--arch", choices=sorted(ARCHITECTURES), repeat=True), "threads": None, "infer_batch": None,
        "train_batch": None, "train_steps": None, "repeats": None, "seed": None,
    })


def run(args: argparse.Namespace) -> int:
    from rtg.bench.net import bench_net

    res = bench_net(**kwargs_from_args(bench_net, args))
    write_json(res, args.json)
    print(f"conv limit {res['conv_limit_gflops']:.1f} GFLOP/s ({res['threads']} threads)")
    for name, m in res["models"].items():
        print(f"  {name:<15} {m['grasps_per_s']:>9.0f} grasps/s ({m['inference_ratio']:.2f} of limit)  "
              f"train {m['samples_per_s']:>8.0f} samples/s ({m['train_ratio']:.2f})")
    lrn = res["lrn"]
    print(f"  LRN fast vs torch: forward x{lrn['speedup_forward']:.2f}, forward+backward x{lrn['speedup_fwd_bwd']:.2f}")
    return 0
