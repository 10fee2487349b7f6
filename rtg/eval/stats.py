"""Success rates with Wilson score intervals."""

from __future__ import annotations

import math
from dataclasses import dataclass

from rtg.errors import ConfigError

__all__ = ["wilson_interval", "summarize_rate", "RateSummary"]


def wilson_interval(k: int, n: int, z: float = 1.959963984540054) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion k/n (default 95 %).

    Returns:
        (low, high) in [0, 1]; (0.0, 1.0) when n == 0.
    """
    if n < 0 or k < 0 or k > n:
        raise ConfigError(f"wilson_interval: expected 0 <= k <= n, found k={k}, n={n}")
    if n == 0:
        return 0.0, 1.0
    p = k / n
    denom = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    return max(0.0, centre - half), min(1.0, centre + half)


@dataclass(frozen=True)
class RateSummary:
    """k successes out of n, with the rate and its 95 % Wilson interval."""

    k: int
    n: int
    rate: float
    low: float
    high: float

    def fraction(self) -> str:
        """``"k/n"``."""
        return f"{self.k}/{self.n}"


def summarize_rate(k: int, n: int) -> RateSummary:
    """A :class:`RateSummary` for k/n (rate 0 when n == 0)."""
    lo, hi = wilson_interval(k, n)
    return RateSummary(k=k, n=n, rate=k / n if n else 0.0, low=lo, high=hi)
