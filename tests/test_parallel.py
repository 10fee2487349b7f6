"""rtg.parallel: serial and process executors give the same results in the right places."""

from __future__ import annotations

import math

import pytest

from rtg.errors import ConfigError
from rtg.parallel import make_executor, run_all


@pytest.mark.parametrize("workers", [1, 2])
def test_executors_agree(workers):
    ex = make_executor("process", workers=workers)
    try:
        # a library function: spawned workers can import it (test modules are not importable there)
        assert run_all(ex, math.factorial, range(7)) == [1, 1, 2, 6, 24, 120, 720]
    finally:
        ex.close()


def test_bad_backend_and_workers():
    with pytest.raises(ConfigError, match="backend"):
        make_executor("dask")
    with pytest.raises(ConfigError, match="workers"):
        make_executor("process", workers=0)


@pytest.mark.slow  # starting a local Ray takes tens of seconds
def test_ray_backend_gives_the_same_results():
    """The Ray path (optional extra ``rtg[cluster]``) runs the same jobs; skipped where Ray is not installed."""
    pytest.importorskip("ray")
    import ray

    ex = make_executor("ray", workers=2)
    try:
        assert run_all(ex, math.factorial, range(7)) == [1, 1, 2, 6, 24, 120, 720]
    finally:
        ray.shutdown()
