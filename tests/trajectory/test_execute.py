"""Closed-loop execution of the iLQR policy on the simulated Panda (PyBullet, DIRECT)."""

from __future__ import annotations

import numpy as np
import pytest

from rtg.errors import ConfigError
from rtg.trajectory.execute import ExecuteConfig, execute_reach
from rtg.trajectory.rotations import quat_angle

sim = pytest.importorskip("rtg.sim")


@pytest.fixture(scope="module")
def world():
    w = sim.World(sim.SimConfig(num_objects=0))
    w.reset(seed=1)
    yield w
    w.close()


def _top_down(yaw: float) -> np.ndarray:
    """Top-down grasp quaternion (x, y, z, w) with the jaw axis rotated by yaw about world z."""
    return np.array([np.cos(yaw / 2), np.sin(yaw / 2), 0.0, 0.0])


def test_policy_reaches_random_targets_without_settling(world):
    rng = np.random.default_rng(7)
    cfg = ExecuteConfig(settle_steps=0)  # the policy alone must arrive
    for _ in range(4):
        world.robot.home()
        goal = np.array([rng.uniform(0.40, 0.70), rng.uniform(-0.20, 0.20), 0.40 + rng.uniform(0.08, 0.15)])
        q_goal = _top_down(rng.uniform(-np.pi / 2, np.pi / 2))
        ex = execute_reach(world, goal, q_goal, config=cfg)
        p, q = world.robot.tcp_pose()  # measured independently of the result
        assert np.linalg.norm(p - goal) < 0.01
        assert quat_angle(q, q_goal) < np.deg2rad(5.0)
        assert not ex.table_contact and world.robot.contacts_with(world.table_id) == 0
        assert ex.success
        # it followed the planned (human-like, constraint-aware) motion, not a shortcut
        dev = np.linalg.norm(ex.tcp - ex.plan.trajectory.x[: len(ex.tcp)], axis=1)
        assert dev.max() < 0.02


def test_replans_when_the_target_moves(world):
    world.robot.home()
    g0, q = np.array([0.50, -0.05, 0.52]), _top_down(0.0)
    moved = g0 + np.array([0.05, 0.12, 0.0])

    def target(i: int):
        return (moved if i >= 25 else g0), q

    ex = execute_reach(world, g0, q, config=ExecuteConfig(settle_steps=0), target_fn=target)
    assert ex.replans == 1
    np.testing.assert_allclose(ex.goal, moved)
    p, qm = world.robot.tcp_pose()
    assert np.linalg.norm(p - moved) < 0.01 and quat_angle(qm, q) < np.deg2rad(5.0)
    assert not ex.table_contact


def test_execute_config_validation():
    with pytest.raises(ConfigError, match="steps_per_control"):
        ExecuteConfig(steps_per_control=0)
    with pytest.raises(ConfigError, match="tol_pos"):
        ExecuteConfig(tol_pos=0.0)
