"""The acrobot: LQR balance in MuJoCo and what the torque limit does (agreement with MuJoCo: test_plants)."""

import numpy as np
import pytest

from lab.experiments import LQRExperiment
from lab.lessons import resolve
from lab.sim import MujocoPlant
from lab.systems import Acrobot


def test_lqr_balances_the_mujoco_acrobot_from_small_deviations_and_saturation_bounds_it(rng):
    exp = LQRExperiment(resolve("acrobot-lqr-balance").experiment_config())
    K = next(exp.iterates()).K
    policy = exp.policy(K)

    def final(x0, seconds=20.0):
        sim = MujocoPlant(exp.system)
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


def design_outcome(tmp_path, **overrides):
    from lab.runs.runner import run_lesson

    lesson = resolve("acrobot-reward-design")
    config = lesson.experiment_config(overrides)
    return run_lesson(lesson.id, config, tmp_path, show_progress=False).summary["above_the_line"]


@pytest.mark.slow
def test_reward_designs_height_swings_up_and_sparse_with_a_short_horizon_does_not(tmp_path):
    """Fuzzy value iteration on 15 × 15 × 11 × 11, 3 torques, 100 s from hanging down (the lesson's numbers:
    height first above the line at 19.4 s and above it 17 % of the time; sparse at γ = 0.9 and ℓ² never)."""
    height = design_outcome(tmp_path / "h")
    assert height["first_above_s"] is not None and height["first_above_s"] < 40 and height["time_above_fraction"] > 0.1
    short = design_outcome(tmp_path / "s", **{"reward.type": "sparse", "gamma": 0.9})
    assert short["first_above_s"] is None and short["time_above_fraction"] == 0.0
    l2 = design_outcome(tmp_path / "l2", **{"reward.type": "l2"})
    assert l2["first_above_s"] is None


def test_reward_designs_are_what_the_reference_says():
    p = Acrobot()
    up, down = p.upright[None], np.zeros((1, 4))
    fast = np.array([[np.pi, 0.0, 4 * np.pi, 0.0]])
    u = np.zeros((1, 1))
    assert p.reward("sparse")(down, u, up)[0] == 0.0 and p.reward("sparse")(up, u, down)[0] == -1.0
    assert p.reward("height")(down, u, up)[0] == pytest.approx(2.0) and p.reward("height")(up, u, down)[0] == pytest.approx(-2.0)
    assert p.reward("l2")(down, u, up)[0] == pytest.approx(0.0) and p.reward("l2")(up, u, fast)[0] == pytest.approx(-1.0)
    assert p.reward("linf")(down, u, up)[0] == pytest.approx(0.0) and p.reward("linf")(up, u, down)[0] == pytest.approx(-1.0)
