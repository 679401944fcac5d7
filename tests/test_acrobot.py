"""The acrobot: LQR balance in MuJoCo and what the torque limit does (agreement with MuJoCo: test_plants)."""

import numpy as np

from lab.lessons import resolve
from lab.lqr_experiment import LQRExperiment
from lab.sim import MujocoPlant


def test_lqr_balances_the_mujoco_acrobot_from_small_deviations_and_saturation_bounds_it(rng):
    exp = LQRExperiment(resolve("acrobot-lqr-balance").experiment_config())
    K = next(exp.iterates()).K
    policy = exp.policy(K)

    def final(x0, seconds=20.0):
        sim = MujocoPlant("acrobot", exp.system.dt)
        sim.set_state(x0)
        x = sim.state()
        for _ in range(int(seconds / exp.system.dt)):
            x = sim.step(policy(x[None])[0])
        return exp.deviation(x)[0]

    for d in (np.array([0.008, -0.008, 0, 0]), *rng.uniform(-0.004, 0.004, size=(3, 4))):
        assert np.abs(final(exp.system.upright + d)).max() < 1e-3, d
    assert np.abs(final(exp.system.upright + [0.02, -0.02, 0, 0])).max() > 0.5  # |τ| ≤ 1 N m cannot hold it
    inside = exp.region_of_attraction(policy)
    assert 0.02 < inside.mean() < 0.8 and inside[30, 20]  # the centre of the ±0.05-rad slice is caught
