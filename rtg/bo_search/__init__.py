"""Bayesian grasp search: a NumPy Gaussian process, UCB / EI acquisitions maximised by DIRECT + L-BFGS-B,
the search loop, and the Monte-Carlo and cross-entropy (CEM) baselines.

See ``DESIGN.md``: ``GPUCB(bounds, budget=50).maximize(objective, rng=...)`` with a batched objective
``objective(X (n, d)) -> (n,)``.
"""

from __future__ import annotations

from rtg.bo_search.gp import GaussianProcess, GPConfig, as_bounds

__all__ = ["GaussianProcess", "GPConfig", "as_bounds"]
