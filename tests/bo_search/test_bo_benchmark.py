"""The benchmark's bookkeeping (with a known synthetic problem) and one tiny run of the real CLI."""

from __future__ import annotations

import json

import numpy as np
import pytest

from rtg.bo_search.benchmark import BenchConfig, dense_grid_optimum, run_benchmark
from rtg.errors import ConfigError


class _Bump:
    """Known problem: one bump of height 2 at (0.3, −0.2) on [−1, 1]², zero plateau elsewhere."""

    periodic: dict = {}

    def __init__(self, name: str, dims: int) -> None:
        self.bounds = np.array([[-1.0, 1.0], [-1.0, 1.0]])

    def __call__(self, X: np.ndarray) -> np.ndarray:
        r2 = np.sum((np.atleast_2d(X) - [0.3, -0.2]) ** 2, axis=1)
        return 2.0 * np.maximum(1.0 - r2 / 0.25, 0.0)


def test_dense_grid_optimum() -> None:
    x, y, n = dense_grid_optimum(_Bump("x", 2), (41, 41))
    assert n == 41 * 41
    np.testing.assert_allclose(x, [0.3, -0.2], atol=1e-12)
    assert y == pytest.approx(2.0)


def test_run_benchmark_layout_and_counts(tmp_path) -> None:
    cfg = BenchConfig(objects=("sphere",), methods=("random", "ucb"), repeats=3, budget=12, grid_2d=41)
    out = run_benchmark(cfg, progress=False, plot_dir=tmp_path, problem_factory=_Bump)
    e = out["results"]["2"]["sphere"]
    assert e["optimum"]["y_star"] == pytest.approx(2.0)
    for m in ("random", "ucb"):
        for lev in ("20", "10", "5"):
            s = e[m]["trials_to"][lev]
            assert set(s) == {"median", "q1", "q3", "n_seeds", "n_reached"}
            assert s["n_seeds"] == 3 and 0 <= s["n_reached"] <= 3
            assert 1 <= s["q1"] <= s["median"] <= s["q3"] <= cfg.budget + 1
        # stricter levels never need fewer trials
        tt = e[m]["trials_to"]
        assert tt["20"]["median"] <= tt["10"]["median"] <= tt["5"]["median"]
    # recompute one method's trials-to-20 % by hand from the same seeds
    from rtg.bo_search import RandomSearch

    firsts = []
    for r in range(3):
        res = RandomSearch(np.array([[-1.0, 1.0]] * 2), 12).maximize(_Bump("s", 2), np.random.default_rng([0, r]))
        firsts.append(res.trials_to(0.8 * 2.0) or 13)
    assert e["random"]["trials_to"]["20"]["median"] == float(np.median(firsts))
    assert (tmp_path / "convergence_2d.png").stat().st_size > 0
    json.dumps(out)  # JSON-ready


def test_bench_config_errors() -> None:
    with pytest.raises(ConfigError, match="objects"):
        BenchConfig(objects=("teapot",))
    with pytest.raises(ConfigError, match="methods"):
        BenchConfig(methods=("annealing",))
    with pytest.raises(ConfigError, match="dims"):
        BenchConfig(dims=("3",))


def test_cli_tiny_run(tmp_path) -> None:
    pytest.importorskip("pybullet")
    from rtg.cli import main
    path = tmp_path / "bo.json"
    rc = main(["bench", "bo", "--objects", "cuboid", "--methods", "random,cem", "--repeats", "2", "--budget", "8",
               "--json", str(path), "--no-overhead", "--quiet"])
    assert rc == 0
    out = json.loads(path.read_text())
    s = out["results"]["2"]["cuboid"]["cem"]["trials_to"]["10"]
    assert s["n_seeds"] == 2
    assert out["results"]["2"]["cuboid"]["optimum"]["y_star"] > 0  # a centred top-down grasp holds a box
