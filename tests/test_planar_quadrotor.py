"""The planar quadrotor: numpy model vs MuJoCo, linearization vs finite differences, LQR hover in MuJoCo."""

import numpy as np

from lab.config import make_config
from lab.lqr_experiment import LQRExperiment
from lab.sim import MujocoPlant
from lab.systems import PlanarQuadrotor

HOVER = {"system": "planar_quadrotor", "gamma": 1.0, "algorithm": {"name": "lqr"},
         "reward": {"q": [10.0, 10.0, 1.0, 1.0, 1.0, 0.1], "r": 1000.0},
         "evaluation": {"initial_state": [0.2, -0.1, 0.1, 0.0, 0.0, 0.0], "duration_s": 5.0, "goal_center": [0.0] * 6,
                        "goal_radius": [0.01, 0.01, 0.02, 0.05, 0.05, 0.1], "hold_s": 1.0}}


def test_numpy_model_and_mujoco_agree(rng):
    """Same RK4 at 10 ms over 2 s of thrusts around hover: within 1e-10."""
    p = PlanarQuadrotor()
    sim = MujocoPlant("planar_quadrotor", p.dt)
    x = np.array([[0.1, 0.05, 0.2, -0.3, 0.1, 0.5]])
    sim.set_state(x[0])
    for _ in range(200):
        u = p.u_hover[None] + rng.uniform(-0.02, 0.02, size=(1, 2))
        x = p.step(x, u)
        np.testing.assert_allclose(sim.step(u[0]), x[0], atol=1e-10)


def test_hover_is_an_equilibrium_and_the_linearization_matches_finite_differences():
    p = PlanarQuadrotor()
    np.testing.assert_allclose(p.dynamics(p.upright[None], p.u_hover[None]), 0, atol=1e-15)
    A, B = p.linearize()
    h = 1e-6
    for i, e in enumerate(np.eye(6) * h):
        col = (p.dynamics((p.upright + e)[None], p.u_hover[None]) - p.dynamics((p.upright - e)[None], p.u_hover[None]))[0]
        np.testing.assert_allclose(col / (2 * h), A[:, i], atol=1e-8)
    for i, e in enumerate(np.eye(2) * h):
        col = (p.dynamics(p.upright[None], (p.u_hover + e)[None]) - p.dynamics(p.upright[None], (p.u_hover - e)[None]))[0]
        np.testing.assert_allclose(col / (2 * h), B[:, i], rtol=1e-8)


def test_lqr_holds_hover_in_mujoco_from_small_deviations(rng):
    exp = LQRExperiment(make_config(HOVER))
    K = next(exp.iterates()).K
    policy = exp.policy(K)
    for x0 in (np.array(HOVER["evaluation"]["initial_state"]), *rng.uniform(-0.05, 0.05, size=(3, 6))):
        sim = MujocoPlant("planar_quadrotor", exp.system.dt)
        sim.set_state(x0)
        x = sim.state()
        us = []
        for _ in range(500):  # 5 s
            u = policy(x[None])[0]
            us.append(u)
            x = sim.step(u)
        assert np.abs(x).max() < 1e-2, x0
        assert np.all(np.array(us) >= 0) and np.all(np.array(us) <= 0.15)  # thrusts within the rotors' range
    assert exp.evaluate(K).success
