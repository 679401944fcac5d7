"""REINFORCE on the scalar LQ problem: its gradient estimate against the closed-form expected return's
finite difference, the baseline's variance reduction, and the learned gain against the LQR gain."""

import numpy as np
import pytest

from lab.algorithms import reinforce
from lab.algorithms.errors import Diverged
from lab.experiments import LQRExperiment
from lab.lessons import resolve
from lab.systems.scalar import Scalar

PLANT, GAMMA, SIGMA, T = Scalar(), 0.9, 0.5, 30
REWARD = PLANT.reward("quadratic", [1.0], 1.0)


def expected_return(k: float) -> float:
    """E Σ_{t<T} γᵗ r_t from x₀ = 1 under u = −kx + σε: m_{t+1} = (a − bk)² m_t + b²σ², E r_t = −(1 + k²) m_t − σ²."""
    c, m, total = PLANT.a - PLANT.b * k, 1.0, 0.0
    for t in range(T):
        total -= GAMMA**t * ((1 + k * k) * m + SIGMA**2)
        m = c * c * m + PLANT.b**2 * SIGMA**2
    return total


def estimate(k: float, episodes: int, seed: int = 0, baseline: bool = True):
    return reinforce.score_function_gradient(np.array([[k]]), PLANT.step, REWARD, np.ones((episodes, 1)), T, GAMMA,
                                             SIGMA, np.random.default_rng(seed), baseline)


@pytest.mark.parametrize("k", [0.3, 0.6, 0.9, 1.5])
def test_gradient_estimate_agrees_with_the_finite_difference_of_the_expected_return(k):
    g, R, per_episode = estimate(k, 200_000)
    stderr = per_episode.std(axis=0)[0, 0] / np.sqrt(len(R))
    h = 1e-5
    fd = (expected_return(k + h) - expected_return(k - h)) / (2 * h)
    assert abs(g[0, 0] - fd) < 4 * stderr, (g[0, 0], fd, stderr)
    assert R.mean() == pytest.approx(expected_return(k), abs=4 * R.std() / np.sqrt(len(R)))


def test_the_baseline_cuts_the_variance_of_the_estimate():
    _, _, with_b = estimate(0.6, 20_000)
    _, _, without = estimate(0.6, 20_000, baseline=False)
    assert without.std() > 3 * with_b.std()


def test_lesson_learns_a_gain_near_the_discounted_lqr_gain_and_same_seed_same_path():
    config = resolve("reinforce-lqr").experiment_config()
    paths = []
    for _ in range(2):
        exp = LQRExperiment(config)
        gains = []
        for it in exp.iterates():
            gains.append(float(it.K[0, 0]))
            if exp.done(it):
                break
        paths.append(gains)
    assert paths[0] == paths[1] and len(paths[0]) == 200
    k_star = float(exp.optimum[0][0, 0])  # 0.872 for γ = 0.9
    assert abs(paths[0][0] - 0.3) > 0.1  # it moved
    assert abs(np.mean(paths[0][-50:]) - k_star) < 0.05  # 0.847 for seed 0; the horizon-30 optimum is 0.870


def test_a_destabilizing_start_is_refused_with_a_reason():
    exp = LQRExperiment(resolve("reinforce-lqr").experiment_config({"lqr.initial_gain": [-0.5]}))
    with pytest.raises(Diverged, match="REINFORCE diverged"):
        for _ in zip(range(5), exp.iterates()):
            pass
