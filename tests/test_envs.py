"""The Gymnasium environments: Gymnasium's own checker, random transitions against MuJoCo, the documented rewards."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import lab.envs  # noqa: F401  (registers the environments)
from lab.envs import ENVIRONMENTS
from lab.sim import MujocoPlant


@pytest.mark.parametrize("env_id", list(ENVIRONMENTS))
def test_gymnasium_checker_passes(env_id):
    env = gym.make(env_id)
    check_env(env.unwrapped, skip_render_check=True)


def wrapped(d: np.ndarray, angles) -> np.ndarray:
    d = d.copy()
    d[..., angles] = (d[..., angles] + np.pi) % (2 * np.pi) - np.pi
    return d


# The rewards the environments' docstrings promise, written out here (not taken from the lab's reward code):
# ρ(x, u, x') for one transition; u in the plant's unit.
REWARDS = {
    "lab/Pendulum-v0": lambda x, u, xn: -(5 * x[0] ** 2 + 0.1 * x[1] ** 2) - u[0] ** 2,
    "lab/CartPole-v0": lambda x, u, xn: -(x[0] ** 2 + 10 * wrapped(x, [1])[1] ** 2 + x[2] ** 2 + x[3] ** 2)
    - 0.1 * u[0] ** 2,
    "lab/Acrobot-v0": lambda x, u, xn: 0.0 if -np.cos(xn[0]) - np.cos(xn[0] + xn[1]) > 1 else -1.0,
    "lab/PlanarQuadrotor-v0": lambda x, u, xn: -float(np.dot([10, 10, 1, 1, 1, 0.1], wrapped(x, [2]) ** 2))
    - 1000 * float(np.sum((u - 0.027 * 9.81 / 2) ** 2)),
    "lab/Quadrotor-v0": lambda x, u, xn: -float(np.dot([10] * 3 + [1] * 6 + [0.1] * 3, wrapped(x, [3, 4, 5]) ** 2))
    - 1000 * float(np.sum((u - 0.027 * 9.81 / 4) ** 2)),
}


@pytest.mark.parametrize("env_id", list(ENVIRONMENTS))
def test_random_transitions_match_mujoco_and_pay_the_documented_reward(env_id):
    """Each step of the environment against an independent simulator (the plant's MJCF in MuJoCo, started from the
    same state) and its reward against the formula of its docstring."""
    env = gym.make(env_id)
    plant = env.unwrapped.system
    sim = MujocoPlant(plant)
    angles = [i for i, unit in enumerate(plant.state_units) if unit == "rad"]
    x, _ = env.reset(seed=3)
    env.action_space.seed(3)
    for _ in range(100):
        u = env.action_space.sample().astype(np.float64)
        sim.set_state(x)
        expected = sim.step(u)
        x_next, r, terminated, truncated, _ = env.step(u)
        np.testing.assert_allclose(wrapped(x_next - expected, angles), 0, atol=1e-8)
        assert r == pytest.approx(REWARDS[env_id](x, u, x_next), rel=1e-9, abs=1e-12)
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
