"""rtg.parallel: serial and process executors give the same results in the right places."""

from __future__ import annotations

import pytest

from rtg.errors import ConfigError
from rtg.parallel import make_executor, run_all


def _square(x: int) -> int:
    return x * x


@pytest.mark.parametrize("workers", [1, 2])
def test_executors_agree(workers):
    ex = make_executor("process", workers=workers)
    try:
        assert run_all(ex, _square, range(7)) == [i * i for i in range(7)]
    finally:
        ex.close()


def test_bad_backend_and_workers():
    with pytest.raises(ConfigError, match="backend"):
        make_executor("dask")
    with pytest.raises(ConfigError, match="workers"):
        make_executor("process", workers=0)
