"""A tiny end-to-end run of the real ``rtg bench trajectory`` command."""

from __future__ import annotations

import json

import pytest

from rtg.cli import main


def test_bench_trajectory_cli_writes_documented_json(tmp_path, capsys):
    out = tmp_path / "bench.json"
    rc = main(["bench", "trajectory", "--n-reaches", "1", "--repeats", "1", "--horizon", "40",
               "--no-crocoddyl", "--json", str(out), "--plots", str(tmp_path / "plots")])
    assert rc == 0
    rep = json.loads(out.read_text())
    for cond in ("no_obstacle", "obstacle"):
        for gen in ("plain_dmp", "dmp_ilqr", "min_jerk"):
            assert rep["generators"][cond][gen]["path_length_mean"] > 0
    assert rep["generators"]["obstacle"]["dmp_ilqr"]["obstacle_penetration_max"] == 0.0
    lqr = rep["optimisers"]["lqr"]
    assert lqr["horizon"] == 40 and lqr["crocoddyl"] is None
    # same optimum from both optimisers on the LQR problem
    assert abs(lqr["shooting_lbfgsb"]["cost"] - lqr["ilqr"]["cost"]) <= 1e-6 * lqr["ilqr"]["cost"]
    # the default config (μ from 0) solves the LQR in one iteration; Tassa's μ = 1 start reaches the same cost
    assert lqr["ilqr"]["mu_init"] == 0.0 and lqr["ilqr"]["iterations"] == 1 and lqr["ilqr"]["converged"]
    assert lqr["ilqr_tassa"]["mu_init"] == 1.0 and lqr["ilqr_tassa"]["converged"]
    assert abs(lqr["ilqr_tassa"]["cost"] - lqr["ilqr"]["cost"]) <= 1e-9 * lqr["ilqr"]["cost"]
    assert "ratio_ilqr_to_crocoddyl_ddp" not in lqr  # no Crocoddyl, no ratio
    assert all((tmp_path / "plots" / f).exists() for f in ("trajectory_generators.png", "trajectory_optimisers.png"))
    assert "ilqr_ms" in capsys.readouterr().out


def test_bench_reports_the_crocoddyl_ratio_on_the_same_problem():
    pytest.importorskip("crocoddyl")
    from rtg.bench.trajectory import TrajectoryBenchConfig, run_benchmark

    lqr = run_benchmark(TrajectoryBenchConfig(n_reaches=1, repeats=1, lqr_horizon=40))["optimisers"]["lqr"]
    ddp = lqr["crocoddyl"]["SolverDDP"]
    assert abs(ddp["cost"] - lqr["ilqr"]["cost"]) <= 1e-9 * lqr["ilqr"]["cost"]  # same problem, same optimum
    assert lqr["ratio_ilqr_to_crocoddyl_ddp"] == pytest.approx(lqr["ilqr"]["time_ms"] / ddp["time_ms"], rel=1e-12)
    assert lqr["ratio_ilqr_tassa_to_crocoddyl_ddp"] == pytest.approx(
        lqr["ilqr_tassa"]["time_ms"] / ddp["time_ms"], rel=1e-12
    )
