"""The planar quadrotor: LQR hover in MuJoCo about the hover thrust (agreement with MuJoCo: test_plants)."""

import numpy as np

from lab.experiments import LQRExperiment
from lab.sim import MujocoPlant
from lab.spec.config import make_config

HOVER = {"system": "planar_quadrotor", "gamma": 1.0, "algorithm": {"name": "lqr"},
         "reward": {"q": [10.0, 10.0, 1.0, 1.0, 1.0, 0.1], "r": 1000.0},
         "evaluation": {"initial_state": [0.2, -0.1, 0.1, 0.0, 0.0, 0.0], "duration_s": 5.0, "goal_center": [0.0] * 6,
                        "goal_radius": [0.01, 0.01, 0.02, 0.05, 0.05, 0.1], "hold_s": 1.0}}


def test_lqr_holds_hover_in_mujoco_from_small_deviations(rng):
    exp = LQRExperiment(make_config(HOVER))
    K = next(exp.iterates()).K
    policy = exp.policy(K)
    for x0 in (np.array(HOVER["evaluation"]["initial_state"]), *rng.uniform(-0.05, 0.05, size=(3, 6))):
        sim = MujocoPlant(exp.system)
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


def test_quadrotor_flies_to_a_moved_setpoint_in_mujoco_and_recovers_from_a_push():
    """From hover at the origin to (0.5, −0.3, 0.2) m: within 1 cm after 3 s; a kick of 0.8 m/s and 5 rad/s is
    recovered within 1 cm after 4 s; thrusts always within [0, 0.15] N."""
    from lab.lessons import resolve
    from lab.ui.views import QuadrotorView

    exp = LQRExperiment(resolve("quadrotor-lqr-hover").experiment_config())
    K = next(exp.iterates()).K
    x_ref = np.zeros(12)
    x_ref[:3] = [0.5, -0.3, 0.2]
    policy = exp.policy(K, x_ref)
    sim = MujocoPlant(exp.system)
    sim.set_state(np.zeros(12))

    def fly(seconds):
        x, us = sim.state(), []
        for _ in range(int(round(seconds / exp.system.dt))):
            u = policy(x[None])[0]
            us.append(u)
            x = sim.step(u)
        assert np.all(np.array(us) >= 0) and np.all(np.array(us) <= 0.15)
        return x

    assert np.linalg.norm(fly(3.0)[:3] - x_ref[:3]) < 0.01
    sim.set_state(sim.state() + QuadrotorView.PUSH)
    assert np.linalg.norm(fly(4.0)[:3] - x_ref[:3]) < 0.01
