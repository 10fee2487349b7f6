"""Random generators from what callers pass as ``rng``: a Generator, an int seed, or None."""

from __future__ import annotations

import numpy as np

from rtg.errors import ConfigError

__all__ = ["as_generator"]


def as_generator(rng: np.random.Generator | int | None, *, default_seed: int | None = None,
                 name: str = "rng") -> np.random.Generator:
    """The generator to draw from.

    Args:
        rng: a :class:`numpy.random.Generator` (returned as is, so the caller's stream advances), an int
            seed >= 0 (``np.random.default_rng(seed)``), or None.
        default_seed: the seed None stands for; None: None is refused.
        name: how to call the argument in messages.

    Returns:
        A :class:`numpy.random.Generator`.

    Raises:
        ConfigError: anything else (a bool, a negative or non-integer seed, None without a default).
    """
    if isinstance(rng, np.random.Generator):
        return rng
    if rng is None and default_seed is not None:
        return np.random.default_rng(default_seed)
    if isinstance(rng, (int, np.integer)) and not isinstance(rng, bool) and rng >= 0:
        return np.random.default_rng(int(rng))
    allowed = "a numpy Generator or an int seed >= 0" + (" or None" if default_seed is not None else "")
    raise ConfigError(f"{name}: expected {allowed}, found {rng!r}")
