"""The reaching problem: obstacle on the straight line, table clearance, exact goal in the model."""

from __future__ import annotations

import numpy as np
import pytest

from rtg.errors import ConfigError, TrajectoryError
from rtg.trajectory.reaching import Obstacles, ReachConfig, plan_reach
from rtg.trajectory.rotations import quat_angle

X0 = np.array([0.30, 0.0, 0.70])


@pytest.mark.parametrize("goal", [np.array([0.60, 0.10, 0.50]), np.array([0.45, -0.18, 0.48])])
def test_avoids_sphere_on_straight_line_and_reaches_goal(goal):
    centre = 0.5 * (X0 + goal)
    radius = 0.07
    plan = plan_reach(X0, goal, Obstacles.spheres([centre], [radius]), table_height=0.40)
    X = plan.result.X
    # independent check of the clearance: distance of the densely resampled path to the centre
    t_fine = np.linspace(0, plan.trajectory.t[-1], 2000)
    P = np.stack([np.interp(t_fine, plan.trajectory.t, X[:, j]) for j in range(3)], axis=1)
    assert np.linalg.norm(P - centre, axis=1).min() >= radius
    assert np.linalg.norm(plan.reference.x - centre, axis=1).min() < radius  # the DMP alone would collide
    assert X[:, 2].min() >= 0.40 + 0.02 - 0.005  # above the table with (most of) its margin
    assert np.linalg.norm(X[-1, :3] - goal) < 1e-3  # at the goal, in the model
    assert np.linalg.norm(X[-1, 3:]) < 1e-2
    assert plan.max_violation == 0.0
    # the returned states are the model's rollout of the returned controls
    np.testing.assert_allclose(plan.dynamics.rollout(X[0], plan.result.U), X, atol=1e-10)


def test_table_constraint_lifts_a_low_reach():
    goal = np.array([0.65, 0.0, 0.43])
    low = ReachConfig(table_margin=0.0)
    plan = plan_reach(np.array([0.30, 0.0, 0.45]), goal, None, table_height=0.42, config=low)
    assert plan.trajectory.x[:, 2].min() >= 0.42 - 1e-3
    assert np.linalg.norm(plan.trajectory.x[-1] - goal) < 1e-3


def test_no_obstacle_plan_stays_near_the_dmp_and_orients():
    goal = np.array([0.55, 0.05, 0.52])
    q0 = np.array([1.0, 0.0, 0.0, 0.0])
    qg = np.array([0.9659258, 0.0, 0.0, 0.258819])  # 30° yaw-ish away
    plan = plan_reach(X0, goal, q0=q0, q_goal=qg)
    dev = np.linalg.norm(plan.trajectory.x - plan.reference.x, axis=1)
    assert dev.max() < 0.01  # only the exact-goal correction
    assert plan.result.converged
    assert quat_angle(plan.trajectory.q[-1], qg) < 1e-6
    K = plan.result.K
    assert K.shape == (plan.result.U.shape[0], 3, 6) and np.all(np.isfinite(K))


def test_bad_reach_input():
    with pytest.raises(TrajectoryError, match="goal"):
        plan_reach(X0, np.array([2.0, 0.0, 0.5]))
    with pytest.raises(TrajectoryError, match="goal"):
        plan_reach(X0, np.array([0.5, 0.0, 0.405]), table_height=0.40)
    with pytest.raises(TrajectoryError, match="x0"):
        plan_reach(np.array([np.nan, 0, 0]), np.array([0.5, 0.0, 0.5]))
    with pytest.raises(TrajectoryError, match="radius"):
        Obstacles.spheres([[0.5, 0, 0.5], [0.4, 0, 0.5]], [0.1])
    with pytest.raises(ConfigError, match="dt"):
        ReachConfig(dt=0.0)
    with pytest.raises(ConfigError, match="workspace"):
        ReachConfig(workspace_lo=(1.0, 0.0, 0.0), workspace_hi=(0.0, 1.0, 1.0))
