"""The compiled inner loops (lab/compiled/online.py) against the readable code they stand for.

The plant's step, the reward and the local bases' features are the same floating-point operations: equal bit for
bit. A whole episode differs only in the order of a dot product's sums (numpy's matmul blocks them): θ and the
returns agree to rounding, and a whole lesson's outcome is the same."""

from itertools import islice

import numpy as np
import pytest

from lab.algorithms import actor_critic, td_control
from lab.algorithms.plugins import replaced
from lab.approximators.grid import Grid
from lab.approximators.interpolation import Interpolation
from lab.approximators.rbf import RBF
from lab.approximators.tiles import TileCoding
from lab.compiled import online, rollouts
from lab.experiments import make_experiment
from lab.lessons import resolve
from lab.systems.acrobot import Acrobot
from lab.systems.held import Held
from lab.systems.pendulum import Pendulum
from lab.systems.rewards import quadratic_reward_one


def _states(n: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.column_stack([rng.uniform(-4, 4, n), rng.uniform(-60, 60, n)])  # beyond the box too


@pytest.mark.parametrize("hold", [1, 6])
def test_the_compiled_pendulum_step_is_step_one_bit_for_bit(hold):
    plant = Pendulum()
    readable = Held(plant, hold) if hold > 1 else plant
    rng = np.random.default_rng(1)
    for x, u in zip(_states(500), rng.uniform(-5, 5, 500)):
        assert online.pendulum_step(x[0], x[1], u, np.array(plant.compiled_params()), hold) == \
            readable.step_one(tuple(x), u)


def test_the_compiled_acrobot_step_is_the_batched_step_bit_for_bit():
    """Its scalar factors are the ones numpy's expression computes, its operations in the same order."""
    plant = Acrobot()
    rng = np.random.default_rng(2)
    x = rng.uniform(1.3 * plant.x_low, 1.3 * plant.x_high, (3000, 4))  # beyond the speed limits and the wrap too
    u = rng.uniform(-1.5, 1.5, (3000, 1))
    compiled, p = np.empty_like(x), np.asarray(plant.compiled_params(), float)
    for i in range(len(x)):
        rollouts.acrobot_step(x[i], u[i, 0], p, compiled[i])
    np.testing.assert_array_equal(compiled, plant.step(x, u))


def test_the_compiled_reward_is_quadratic_reward_one_bit_for_bit():
    q, r = (5.0, 0.1), 1.0
    rho = quadratic_reward_one(q, r)
    for x, u in zip(_states(200), np.linspace(-3, 3, 200)):
        assert online.quadratic_reward(x, u, np.array(q), r) == rho(tuple(x), u)


def _compiled_weights(basis, x):
    plan_basis = online.basis_record(basis)
    active = {online.INTERPOLATION: len(plan_basis[5]), online.TILES: int(plan_basis[5][0]),
              online.RBF: basis.n_features}[plan_basis[0]]
    cols, w = np.empty(active, np.int64), np.empty(active)
    online.weights(plan_basis, np.asarray(x, float), cols, w, np.empty(len(x)))
    return cols, w


@pytest.mark.parametrize("basis", [
    Interpolation(Grid(np.array([-np.pi, -15 * np.pi]), np.array([np.pi, 15 * np.pi]), (21, 11))),
    Interpolation(Grid(np.array([-1.0, -2.0, 0.0]), np.array([1.0, 2.0, 3.0]), (5, 4, 3))),
    TileCoding([-np.pi, -15 * np.pi], [np.pi, 15 * np.pi], (8, 8), tilings=8),
], ids=["interpolation-2d", "interpolation-3d", "tiles"])
def test_compiled_local_features_are_weights_one_bit_for_bit(basis):
    d = len(basis.grid.shape) if hasattr(basis, "grid") else 2
    rng = np.random.default_rng(2)
    for x in rng.uniform(-12, 12, (300, d)):
        cols, w = basis.weights_one(x)
        got_cols, got_w = _compiled_weights(basis, x)
        np.testing.assert_array_equal(got_cols, cols)
        np.testing.assert_array_equal(got_w, w)


def test_compiled_rbf_features_agree_with_features_one():
    basis = RBF(Grid(np.array([-np.pi, -15 * np.pi]), np.array([np.pi, 15 * np.pi]), (15, 9)), width=1.0)
    for x in _states(200):
        cols, w = _compiled_weights(basis, x)
        np.testing.assert_array_equal(cols, np.arange(basis.n_features))
        np.testing.assert_allclose(w, basis.features_one(x), rtol=1e-13, atol=1e-300)  # numpy sums pairwise


def _episodes(lesson_id, overrides, compiled: bool, n: int):
    exp = make_experiment(resolve(lesson_id).experiment_config(overrides))
    module = actor_critic if exp.config.algorithm.name == "actor_critic" else td_control
    run = module.run
    module.run = lambda *a, **k: run(*a, compiled=compiled, **k)
    try:
        return list(islice(exp.iterates(), n))
    finally:
        module.run = run


@pytest.mark.parametrize("lesson_id, overrides", [
    ("pendulum-q-learning", {"online.replay": False}),
    ("pendulum-q-learning", {}),                                     # replay: 32 stored transitions a step
    ("pendulum-q-learning", {"online.replay": False, "approximator.type": "rbf", "approximator.grid": [9, 7]}),
    ("pendulum-sarsa", {}),
    ("pendulum-sarsa", {"approximator.type": "tiles"}),
    ("pendulum-sarsa", {"online.replay": True}),                     # replayed (x, u, r, x', u')
    # RBFs, 30-ms decisions (a held input); σ = 1: the default's σ = 3 explores chaotically enough that the two
    # orders of summation part by 1e-10 within six episodes (the same updates: see the lesson on last bits)
    ("pendulum-actor-critic", {"online.sigma": 1.0, "online.decision_steps": 6, "gamma": 0.97}),
])
def test_compiled_episodes_agree_with_the_readable_ones(lesson_id, overrides):
    fast, readable = (_episodes(lesson_id, overrides, c, 6) for c in (True, False))
    for a, b in zip(fast, readable):
        scale = max(1.0, float(np.abs(b.theta).max()))
        assert float(np.abs(a.theta - b.theta).max()) <= 1e-11 * scale, a.k
        assert a.diagnostics["episode_return"] == pytest.approx(b.diagnostics["episode_return"], rel=1e-11)
        np.testing.assert_allclose(a.trajectory, b.trajectory, rtol=0, atol=1e-9)
    assert float(np.abs(fast[-1].theta).max()) > 0  # it learned something


def test_a_lesson_s_outcome_is_the_same_compiled():
    """100 episodes of SARSA: the same greedy rollout and the same learning curve to rounding."""
    fast, readable = (_episodes("pendulum-sarsa", {}, c, 100) for c in (True, False))
    exp = make_experiment(resolve("pendulum-sarsa").experiment_config({}))
    a, b = exp.evaluate(fast[-1].theta), exp.evaluate(readable[-1].theta)
    assert (a.success, a.time_to_goal_s) == (b.success, b.time_to_goal_s)
    assert a.discounted_return == pytest.approx(b.discounted_return, rel=1e-9)
    np.testing.assert_allclose([i.diagnostics["episode_return"] for i in fast],
                               [i.diagnostics["episode_return"] for i in readable], rtol=1e-9)


def test_a_student_s_td_step_runs_in_the_readable_loop():
    """Grading plugs a student's q_learning_step in: no compiled copy of the lab's own may stand in for it."""
    calls = []

    def student(q, u, r, q_next, gamma, alpha):
        calls.append(1)
        return alpha * (r + gamma * q_next.max() - q[u])

    with replaced({td_control.q_learning_step: student}):
        _episodes("pendulum-q-learning", {"online.replay": False}, True, 1)
    assert len(calls) > 100



@pytest.mark.parametrize("lesson_id, overrides, stride", [
    ("pendulum-fuzzy-q-iteration", {}, 60),
    ("pendulum-fitted-q-iteration", {"samples": 2000}, 1),   # RBF
    ("pendulum-sarsa", {"approximator.type": "tiles"}, 20),
    ("acrobot-reward-design", {"approximator.grid": [9, 9, 7, 7]}, 40),
])
def test_compiled_greedy_rollouts_agree_with_the_readable_ones(lesson_id, overrides, stride):
    """The run's evaluation: the same trajectories to rounding, the same success and time to goal, and returns
    that differ only in the last digits."""
    exp = make_experiment(resolve(lesson_id).experiment_config(overrides))
    its = list(islice(exp.iterates(), 0, 6 * stride, stride))
    exp.compiled_rollouts = True
    fast = exp.evaluate_iterates(its)
    exp.compiled_rollouts = False
    readable = exp.evaluate_iterates(its)
    for a, b in zip(fast, readable):
        np.testing.assert_allclose(a.x, b.x, rtol=0, atol=1e-9)
        np.testing.assert_array_equal(a.u, b.u)
        assert (a.success, a.time_to_goal_s) == (b.success, b.time_to_goal_s)
        assert a.discounted_return == pytest.approx(b.discounted_return, rel=1e-12)
    if lesson_id == "pendulum-fuzzy-q-iteration":
        assert any(ro.success for ro in fast) and not all(ro.success for ro in fast)
