"""Reaching motion: impedance DMP learned from demonstrations, optimised by a NumPy iLQR.

See ``docs/architecture.md`` (the reach stage) and the module docstrings of :mod:`rtg.trajectory.dmp`,
:mod:`rtg.trajectory.ilqr` and :mod:`rtg.trajectory.reaching`.
"""

from __future__ import annotations

from rtg.trajectory.costs import (
    BoxObstacleCost,
    ConstraintCost,
    Cost,
    CostDerivatives,
    HalfSpaceCost,
    QuadraticCost,
    SpeedLimitCost,
    SphereObstacleCost,
    SumCost,
    table_cost,
    workspace_cost,
)
from rtg.trajectory.demos import load_demo, load_demos, minimum_jerk, shipped_demos, synthesize_demos
from rtg.trajectory.dmp import ImpedanceDMP
from rtg.trajectory.dynamics import Dynamics, LinearDynamics
from rtg.trajectory.execute import ExecuteConfig, ReachExecution, execute_reach
from rtg.trajectory.ilqr import ILQR, ILQRConfig, ILQRResult, box_qp
from rtg.trajectory.reaching import Obstacles, ReachConfig, ReachPlan, default_dmp, plan_reach
from rtg.trajectory.types import Trajectory

__all__ = [
    "BoxObstacleCost",
    "ConstraintCost",
    "Cost",
    "CostDerivatives",
    "Dynamics",
    "ExecuteConfig",
    "HalfSpaceCost",
    "ILQR",
    "ImpedanceDMP",
    "ILQRConfig",
    "ILQRResult",
    "LinearDynamics",
    "Obstacles",
    "ReachConfig",
    "ReachExecution",
    "ReachPlan",
    "QuadraticCost",
    "SpeedLimitCost",
    "SphereObstacleCost",
    "SumCost",
    "Trajectory",
    "box_qp",
    "default_dmp",
    "execute_reach",
    "plan_reach",
    "load_demo",
    "load_demos",
    "minimum_jerk",
    "shipped_demos",
    "synthesize_demos",
    "table_cost",
    "workspace_cost",
]
