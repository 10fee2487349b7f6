"""``rtg bench trajectory``: compare trajectory generators and optimisers (see rtg.bench.trajectory)."""

from __future__ import annotations

import argparse

from rtg._cli._config_args import Opt, add_config_arguments, config_from_args
from rtg.jsonio import dumps

JSON_KEYS = """JSON keys:
  config, reach_config                 the settings used (reach duration, dt, horizon)
  generators.{no_obstacle,obstacle}.{plain_dmp,dmp_ilqr,min_jerk}
      <metric>_mean / <metric>_max     over the reaches, for path_length (m), peak_jerk, mean_jerk (m/s^3),
                                       final_error (m), obstacle_penetration, table_penetration (m),
                                       speed_excess (m/s), planning_time_ms; violation_rate (fraction)
      dmp_ilqr.ms_per_iteration_median / _max   iLQR ms per iteration with the constraint costs
                                       (solve time / backward passes; one = linearise + Riccati + line search)
  optimisers.lqr.{ilqr,ilqr_tassa,shooting_lbfgsb}.{time_ms,iterations,cost,...} LQR, horizon 200, 6-D/3-D
                                       (ilqr: default config, mu_init=0; ilqr_tassa: mu_init=1, Tassa 2012)
  optimisers.lqr.crocoddyl.{SolverDDP,SolverFDDP}.{time_ms,iterations,cost}       null without crocoddyl
  optimisers.lqr.ratio_ilqr_to_crocoddyl_ddp        headline same-run time ratio (default iLQR / DDP)
  optimisers.lqr.ratio_ilqr_to_crocoddyl_fddp, ratio_ilqr_tassa_to_crocoddyl_{ddp,fddp}
  optimisers.constrained.*_median      iLQR vs shooting on the obstacle reaches: cost, ms, iterations
  sim_reaches.{n,success_rate,position_error_m_max,rotation_error_deg_max,table_contacts}
                                       closed-loop reaches on the simulated Panda (with --sim-reaches N)
  plots                                PNG paths (with --plots)"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from rtg.bench.trajectory import TrajectoryBenchConfig

    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.epilog = JSON_KEYS
    parser.add_argument("--json", metavar="PATH", help="write the report here")
    add_config_arguments(parser, TrajectoryBenchConfig, {
        "n_reaches": None, "seed": None, "repeats": None, "lqr_horizon": "--horizon",
        "use_crocoddyl": "--crocoddyl", "plot_dir": Opt("--plots", metavar="DIR"), "sim_reaches": None,
    })


def run(args: argparse.Namespace) -> int:
    from rtg.bench.trajectory import TrajectoryBenchConfig, run_benchmark, write_json

    cfg = config_from_args(TrajectoryBenchConfig, args)
    report = run_benchmark(cfg)
    if args.json:
        write_json(report, args.json)
    lqr = report["optimisers"]["lqr"]
    summary = {
        "ilqr_ms": lqr["ilqr"]["time_ms"],
        "crocoddyl_ddp_ms": (lqr["crocoddyl"] or {}).get("SolverDDP", {}).get("time_ms"),
        "ratio_ilqr_to_crocoddyl_ddp": lqr.get("ratio_ilqr_to_crocoddyl_ddp"),
        "ratio_ilqr_tassa_to_crocoddyl_ddp": lqr.get("ratio_ilqr_tassa_to_crocoddyl_ddp"),
        "ms_per_iteration_constrained": report["generators"]["obstacle"]["dmp_ilqr"]["ms_per_iteration_median"],
        "sim_success_rate": report.get("sim_reaches", {}).get("success_rate"),
    }
    print(dumps(summary))
    return 0
