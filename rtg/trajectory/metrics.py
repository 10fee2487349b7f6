"""Trajectory quality metrics used by the benchmark (positions in metres, world frame; times in seconds)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from rtg.trajectory.costs import ConstraintCost, HalfSpaceCost, SpeedLimitCost, SphereObstacleCost

__all__ = ["path_length", "jerk_profile", "trajectory_metrics"]


def path_length(x: np.ndarray) -> float:
    """Σ‖x_{i+1} − x_i‖ of positions x (N, 3), m."""
    return float(np.sum(np.linalg.norm(np.diff(x, axis=0), axis=1)))


def jerk_profile(x: np.ndarray, dt: float) -> np.ndarray:
    """‖d³x/dt³‖ (N,), m/s³, by second-order finite differences of positions x (N, 3) sampled every dt."""
    j = x
    for _ in range(3):
        j = np.gradient(j, dt, axis=0, edge_order=2)
    return np.linalg.norm(j, axis=1)


def trajectory_metrics(
    x: np.ndarray, dt: float, goal: np.ndarray, constraints: Sequence[ConstraintCost] = ()
) -> dict[str, float]:
    """Path length, peak / mean jerk, final error and constraint violations of one sampled motion.

    Args:
        x: (N, 3) positions, m. dt: sample step, s. goal: (3,) m.
        constraints: terms whose violation (margins not counted) is reported; speed limits use finite-difference
            velocities.

    Returns:
        dict with ``path_length`` (m), ``peak_jerk`` and ``mean_jerk`` (m/s³), ``final_error`` (m),
        ``obstacle_penetration``, ``table_penetration`` (m), ``speed_excess`` (m/s), ``violated`` (0/1).
    """
    j = jerk_profile(x, dt)
    v = np.gradient(x, dt, axis=0, edge_order=2)
    out = {
        "path_length": path_length(x),
        "peak_jerk": float(j.max()),
        "mean_jerk": float(j.mean()),
        "final_error": float(np.linalg.norm(x[-1] - goal)),
        "obstacle_penetration": 0.0,
        "table_penetration": 0.0,
        "speed_excess": 0.0,
    }
    for c in constraints:
        if isinstance(c, SpeedLimitCost):
            out["speed_excess"] = max(out["speed_excess"], float(c.violation(v).max(initial=0.0)))
        elif isinstance(c, HalfSpaceCost) and c.normals.shape[0] == 1:
            out["table_penetration"] = max(out["table_penetration"], float(c.violation(x).max(initial=0.0)))
        elif isinstance(c, (SphereObstacleCost,)) or not isinstance(c, HalfSpaceCost):
            out["obstacle_penetration"] = max(out["obstacle_penetration"], float(c.violation(x).max(initial=0.0)))
    out["violated"] = float(out["obstacle_penetration"] > 0 or out["table_penetration"] > 0 or out["speed_excess"] > 0)
    return out
