"""LQR on the pendulum's upright linearization: MuJoCo holds a small tilt, the 3 V limit loses a large one,
and the region-of-attraction map agrees with both."""

import numpy as np
import pytest

from lab.algorithms import lqr
from lab.experiments import LQRExperiment
from lab.lessons import resolve
from lab.sim import MujocoPlant
from lab.systems import Pendulum
from lab.systems.linear import zero_order_hold

LESSON = resolve("pendulum-lqr-balance")


def experiment(**overrides) -> LQRExperiment:
    return LQRExperiment(LESSON.experiment_config(overrides))


def mujoco_rollout(exp, K, x0, seconds: float) -> tuple[np.ndarray, np.ndarray]:
    sim = MujocoPlant(exp.system)
    sim.set_state(x0)
    policy = exp.policy(K)
    xs, us = [sim.state()], []
    for _ in range(int(round(seconds / exp.system.dt))):
        u = policy(xs[-1][None])[0]
        us.append(u)
        xs.append(sim.step(u))
    return np.array(xs), np.array(us)


def test_zero_order_hold_matches_the_matrix_exponential_series():
    A, B = Pendulum().linearize()
    Ad, Bd = zero_order_hold(A, B, 0.005)
    terms = [np.linalg.matrix_power(A * 0.005, k) / np.prod(np.arange(1, k + 1)) for k in range(12)]
    np.testing.assert_allclose(Ad, sum(terms), rtol=1e-12)
    integral = sum(np.linalg.matrix_power(A, k) * 0.005 ** (k + 1) / np.prod(np.arange(1, k + 2)) for k in range(12))
    np.testing.assert_allclose(Bd, integral @ B, rtol=1e-10)


def test_gain_is_the_dlqr_gain_of_the_discretized_linearization():
    exp = experiment()
    K = next(exp.iterates()).K
    Ad, Bd = zero_order_hold(*Pendulum().linearize(), 0.005)
    np.testing.assert_allclose(K, lqr.dlqr(Ad, Bd, np.diag([5.0, 0.1]), np.eye(1))[0], rtol=1e-9)
    assert np.abs(exp.closed_loop_eigenvalues(K)).max() < 1


def test_mujoco_pendulum_is_held_upright_from_a_small_angle():
    exp = experiment()
    K = next(exp.iterates()).K
    xs, us = mujoco_rollout(exp, K, [0.3, 0.0], 3.0)
    assert np.abs(xs[-200:, 0]).max() < 1e-3 and np.abs(xs[-200:, 1]).max() < 1e-2
    assert np.abs(us).max() <= 3.0


def test_saturated_lqr_loses_a_large_angle_in_mujoco_and_the_unsaturated_one_would_not():
    exp = experiment()
    K = next(exp.iterates()).K
    xs, us = mujoco_rollout(exp, K, [1.2, 0.0], 5.0)
    assert np.abs(xs[-200:, 0]).min() > 0.5  # fallen, not upright
    assert np.mean(np.abs(us) >= 3.0 - 1e-12) > 0.2  # it spent its time on the limit
    # the linear analysis promised stability: the failure is the 3 V saturation, shown on the numpy model
    import dataclasses

    strong = dataclasses.replace(Pendulum(), max_voltage=1e3)
    x = np.array([[1.2, 0.0]])
    for _ in range(1000):
        x = strong.step(x, -exp.deviation(x) @ K.T)
    assert np.abs(x).max() < 1e-3


def test_region_of_attraction_map_contains_the_small_angle_and_not_the_large_one():
    exp = experiment()
    K = next(exp.iterates()).K
    inside = exp.region_of_attraction(exp.policy(K))
    grid = exp.roa_grid
    at = lambda x: inside.ravel()[np.argmin(np.linalg.norm((grid.centers - x) / (grid.high - grid.low), axis=1))]  # noqa: E731
    assert at([0.0, 0.0]) and at([0.3, 0.0])
    assert not at([1.2, 0.0]) and not at([-1.2, 0.0])
    assert 0.05 < inside.mean() < 0.95
    # a gain scaled to 0 does nothing: only the cells that start at the top... none stay there from rest at a tilt
    weak = experiment(**{"lqr.gain_scale": 0.0})
    assert weak.region_of_attraction(weak.policy(K)).mean() < inside.mean()


@pytest.mark.slow
def test_fuzzy_q_iteration_catches_more_of_the_box_than_saturated_lqr():
    from lab.experiments.reference import swing_up_reference

    exp = experiment()
    K = next(exp.iterates()).K
    ref = swing_up_reference(exp)
    assert ref["region_of_attraction"].mean() > exp.region_of_attraction(exp.policy(K)).mean()
    assert ref["region_of_attraction"].ravel()[np.argmin(np.linalg.norm(exp.roa_grid.centers - [-np.pi, 0], axis=1))]
