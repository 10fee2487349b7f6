"""The optional peers (scikit-optimize, BoTorch) behind rtg's Search interface."""

from __future__ import annotations

import importlib.util

import numpy as np
import pytest

from rtg.bench import bo_peers as peers
from rtg.bench.bo import BENCH_METHODS, BenchConfig, _make
from rtg.errors import ConfigError

BOUNDS = np.array([[-1.0, 1.0], [-1.0, 2.0]])
X_STAR = np.array([0.3, 0.4])


def _bowl(X: np.ndarray) -> np.ndarray:
    """Concave quadratic, maximum 1 at X_STAR."""
    return 1.0 - np.sum((np.atleast_2d(X) - X_STAR) ** 2, axis=1)


def _nan_hole(X: np.ndarray) -> np.ndarray:
    y = _bowl(X)
    return np.where(np.atleast_2d(X)[:, 0] < -0.5, np.nan, y)


@pytest.mark.parametrize("name,module", [("skopt", "skopt"), ("botorch", "botorch")])
def test_peer_finds_the_maximum_and_is_deterministic(name: str, module: str) -> None:
    pytest.importorskip(module)
    cls = peers.PEERS[name]
    r1 = cls(BOUNDS, 20).maximize(_bowl, np.random.default_rng(3))
    r2 = cls(BOUNDS, 20).maximize(_bowl, np.random.default_rng(3))
    np.testing.assert_array_equal(r1.X, r2.X)
    assert r1.X.shape == (20, 2) and r1.method == name
    assert np.all((r1.X >= BOUNDS[:, 0]) & (r1.X <= BOUNDS[:, 1]))
    # after its initial design the model must home in: the top 2 % of a 2-D bowl (the best of 20 uniform
    # points gets there in 19 % of runs)
    assert r1.y_best > 0.98, r1.y_best


@pytest.mark.parametrize("name,module", [("skopt", "skopt"), ("botorch", "botorch")])
def test_peer_skips_nan_evaluations(name: str, module: str) -> None:
    pytest.importorskip(module)
    r = peers.PEERS[name](BOUNDS, 14).maximize(_nan_hole, np.random.default_rng(0))
    assert r.n_nan == int(np.isnan(r.y).sum()) and np.all(np.isnan(r.y) == (r.X[:, 0] < -0.5))
    assert np.isfinite(r.y_best)


def test_peers_are_benchmark_methods() -> None:
    assert {"skopt", "botorch"} <= set(BENCH_METHODS)
    BenchConfig(methods=("ei", "skopt", "botorch"))  # accepted by the config


def test_botorch_default_initial_design_is_2_d_plus_1() -> None:
    pytest.importorskip("botorch")
    assert peers.BoTorchSearch(BOUNDS, 20).n_init == 6
    assert peers.BoTorchSearch(np.zeros((4, 2)) + [0.0, 1.0], 20).n_init == 10
    assert peers.SkoptSearch(BOUNDS, 20).n_init == 10  # skopt's default


def test_missing_peer_library_is_a_clear_error(monkeypatch: pytest.MonkeyPatch) -> None:
    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda n, *a: None if n in ("skopt", "botorch") else real(n, *a))
    for name in ("skopt", "botorch"):
        assert not peers.peer_available(name)
        with pytest.raises(ConfigError, match=r"rtg\[peers\]"):
            peers.PEERS[name](BOUNDS, 10)
    with pytest.raises(ConfigError, match="skopt"):
        _make("skopt", type("P", (), {"bounds": BOUNDS, "periodic": {}})(), BenchConfig(methods=("skopt",)))
