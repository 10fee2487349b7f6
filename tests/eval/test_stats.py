"""Wilson intervals against closed-form values and scipy's binomial test."""

from __future__ import annotations

import pytest
from scipy.stats import binomtest

from rtg.errors import ConfigError
from rtg.eval import summarize_rate, wilson_interval


@pytest.mark.parametrize("k, n", [(0, 10), (46, 48), (39, 48), (48, 48), (5, 7)])
def test_wilson_matches_scipy(k, n):
    ci = binomtest(k, n).proportion_ci(confidence_level=0.95, method="wilson")
    lo, hi = wilson_interval(k, n)
    assert lo == pytest.approx(ci.low, abs=1e-9)
    assert hi == pytest.approx(ci.high, abs=1e-9)


def test_edge_cases():
    assert wilson_interval(0, 0) == (0.0, 1.0)
    s = summarize_rate(46, 48)
    assert s.fraction() == "46/48" and s.low < s.rate < s.high
    with pytest.raises(ConfigError):
        wilson_interval(5, 4)
