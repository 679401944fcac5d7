"""The Gymnasium environments: Gymnasium's own checker, and a random rollout equal to the numpy model's."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import lab.envs  # noqa: F401  (registers the environments)
from lab.envs import ENVIRONMENTS


@pytest.mark.parametrize("env_id", list(ENVIRONMENTS))
def test_gymnasium_checker_passes(env_id):
    env = gym.make(env_id)
    check_env(env.unwrapped, skip_render_check=True)


@pytest.mark.parametrize("env_id", list(ENVIRONMENTS))
def test_random_rollout_matches_the_numpy_model_step_by_step(env_id):
    env = gym.make(env_id)
    plant = env.unwrapped.system
    reward = env.unwrapped.reward
    x, _ = env.reset(seed=3)
    env.action_space.seed(3)
    for _ in range(100):
        u = env.action_space.sample()
        x_next, r, terminated, truncated, _ = env.step(u)
        expected = plant.step(x[None], u.astype(np.float64)[None])[0]
        np.testing.assert_array_equal(x_next, expected)
        assert r == pytest.approx(float(reward(x[None], u.astype(np.float64)[None], expected[None])[0]), rel=1e-12)
        if terminated or truncated:
            x, _ = env.reset()
        else:
            x = x_next


def test_same_seed_same_start_and_time_limits():
    env = gym.make("lab/CartPole-v0")
    a, _ = env.reset(seed=11)
    b, _ = env.reset(seed=11)
    np.testing.assert_array_equal(a, b)
    assert env.spec.max_episode_steps == 500 and gym.make("lab/Pendulum-v0").spec.max_episode_steps == 600
