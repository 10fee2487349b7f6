"""A tiny end-to-end run of the real ``rtg bench trajectory`` command."""

from __future__ import annotations

import json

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
    assert all((tmp_path / "plots" / f).exists() for f in ("trajectory_generators.png", "trajectory_optimisers.png"))
    assert "ilqr_ms" in capsys.readouterr().out
