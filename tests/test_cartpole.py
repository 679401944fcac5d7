"""The cart-pole: LQR balancing in MuJoCo, its region of attraction and its gain (agreement with MuJoCo: test_plants)."""

import numpy as np
import pytest

from lab.experiments import LQRExperiment
from lab.lessons import resolve
from lab.sim import MujocoPlant
from lab.systems import CartPole


def test_lqr_balances_the_mujoco_cartpole_from_small_deviations(rng):
    exp = LQRExperiment(resolve("cartpole-lqr-balance").experiment_config())
    K = next(exp.iterates()).K
    assert K[0, 1] < 0 and K[0, 0] < 0  # F = −Kx pushes the cart under a pole leaning towards +x
    policy = exp.policy(K)
    for x0 in (np.array([0.0, 0.2, 0.0, 0.0]), *rng.uniform(-0.1, 0.1, size=(3, 4))):
        sim = MujocoPlant(exp.system)
        sim.set_state(x0)
        x = sim.state()
        for _ in range(300):  # 6 s
            x = sim.step(policy(x[None])[0])
        assert np.abs(x).max() < 1e-2, x0


def test_region_of_attraction_over_theta_and_theta_dot():
    exp = LQRExperiment(resolve("cartpole-lqr-balance").experiment_config())
    K = next(exp.iterates()).K
    inside = exp.region_of_attraction(exp.policy(K))
    centers = exp.roa_grid.centers
    at = lambda th, om: inside.ravel()[np.argmin(np.linalg.norm((centers - [th, om]) / [np.pi, 4.0], axis=1))]  # noqa: E731
    assert exp.roa_axes == (1, 3) and at(0.0, 0.0) and at(0.2, 0.0)
    assert not at(1.5, 0.0) and not at(-np.pi, 0.0)
    assert 0.02 < inside.mean() < 0.6


@pytest.mark.parametrize("q_theta", [1.0, 100.0])
def test_cartpole_lqr_gain_is_dlqr_of_the_zero_order_hold_model(q_theta):
    from lab.algorithms import lqr
    from lab.systems.linear import zero_order_hold

    exp = LQRExperiment(resolve("cartpole-lqr-balance").experiment_config({"reward.q": [1.0, q_theta, 1.0, 1.0]}))
    Ad, Bd = zero_order_hold(*CartPole().linearize(), 0.02)
    np.testing.assert_allclose(next(exp.iterates()).K, lqr.dlqr(Ad, Bd, np.diag([1.0, q_theta, 1.0, 1.0]), 0.1 * np.eye(1))[0],
                               rtol=1e-8)
