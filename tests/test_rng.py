"""rtg.rng.as_generator: what each kind of ``rng`` argument gives."""

from __future__ import annotations

import numpy as np
import pytest

from rtg.errors import ConfigError
from rtg.rng import as_generator


def test_generator_is_passed_through_and_seeds_are_seeds():
    g = np.random.default_rng(3)
    assert as_generator(g) is g
    assert as_generator(np.int64(5)).random() == np.random.default_rng(5).random()
    assert as_generator(None, default_seed=7).random() == np.random.default_rng(7).random()


@pytest.mark.parametrize("bad", [None, True, -1, 1.5, "seed"])
def test_bad_values_are_refused(bad):
    with pytest.raises(ConfigError, match="rng: expected"):
        as_generator(bad)
    if bad is not None:
        with pytest.raises(ConfigError, match="or None"):
            as_generator(bad, default_seed=0)
