"""The gymnasium environment passes gymnasium's checker, is deterministic, and grasps with a good action."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import rtg  # noqa: F401 - registers the environment
from rtg.envs import ENV_ID


@pytest.fixture(scope="module")
def env():
    e = gym.make(ENV_ID, num_objects=1, mask_source="ground_truth")
    yield e
    e.close()


def test_check_env_passes(env):
    check_env(env.unwrapped, skip_render_check=True)


def test_reset_is_deterministic(env):
    a, ia = env.reset(seed=5)
    b, ib = env.reset(seed=5)
    for k in a:
        assert np.array_equal(a[k], b[k]), k
    assert ia == ib
    c, _ = env.reset(seed=6)
    assert not np.array_equal(a["depth"], c["depth"])


def test_a_centred_grasp_lifts_the_object(env):
    obs, info = env.reset(seed=3)
    assert env.observation_space.contains(obs)
    v, u = np.nonzero(obs["mask"])
    z = float(obs["depth"][v, u, 0].min()) + 0.02
    _, reward, terminated, truncated, info = env.step(np.array([u.mean(), v.mean(), z, 0.0], np.float32))
    assert terminated and not truncated
    assert info["discovered"] and info["reached"], info
    assert reward == 1.0 and info["grasped"], info


def test_bad_action_is_rejected(env):
    from rtg.errors import ConfigError

    env.reset(seed=1)
    with pytest.raises(ConfigError):
        env.step(np.array([np.nan, 0, 0, 0]))
