"""Bayesian grasp search: a NumPy Gaussian process, UCB / EI acquisitions maximised by DIRECT + L-BFGS-B,
the search loop, and the Monte-Carlo and cross-entropy (CEM) baselines.

Usage: ``GPUCB(bounds, budget=50).maximize(objective, rng=...)`` with a batched objective
``objective(X (n, d)) -> (n,)``.
"""

from __future__ import annotations

from rtg.bo_search.acquisition import beta_from_slides, expected_improvement, srinivas_beta, ucb
from rtg.bo_search.baselines import CEM, RandomSearch, fit_gmm
from rtg.bo_search.functions import BRANIN, HARTMANN3, TEST_FUNCTIONS, TestFunction, hartmann3, neg_branin
from rtg.bo_search.gp import GaussianProcess, GPConfig, as_bounds
from rtg.bo_search.gp_search import GPUCB, UNINFORMED, WARPS, ExpectedImprovement, imse_points, warp_outputs
from rtg.bo_search.grasp_search import (
    METHODS,
    SEARCH_METHODS,
    GraspObjective,
    GraspPlan,
    GraspSearchConfig,
    SearchFrame,
    grasp_bounds,
    grasp_objective,
    plan_grasp,
    search_frame,
)
from rtg.bo_search.optimize import InnerConfig, maximize_acquisition
from rtg.bo_search.search import Search, SearchResult, initial_design

__all__ = [
    "SEARCH_METHODS",
    "METHODS",
    "GraspSearchConfig",
    "GraspPlan",
    "plan_grasp",
    "grasp_bounds",
    "grasp_objective",
    "GraspObjective",
    "SearchFrame",
    "search_frame",
    "GaussianProcess",
    "GPConfig",
    "as_bounds",
    "ucb",
    "expected_improvement",
    "srinivas_beta",
    "beta_from_slides",
    "InnerConfig",
    "maximize_acquisition",
    "Search",
    "SearchResult",
    "GPUCB",
    "ExpectedImprovement",
    "RandomSearch",
    "CEM",
    "fit_gmm",
    "initial_design",
    "imse_points",
    "UNINFORMED",
    "warp_outputs",
    "WARPS",
    "TestFunction",
    "BRANIN",
    "HARTMANN3",
    "TEST_FUNCTIONS",
    "neg_branin",
    "hartmann3",
]
