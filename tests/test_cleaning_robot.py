"""Q-iteration on the cleaning robot reproduces the lecture's table, iteration by iteration."""

import numpy as np
from conftest import run_to_end

# Q_ℓ(x, left); Q_ℓ(x, right) for x = 0..5, ℓ = 0..4 (problems.md).
TABLE = {
    1: [(0, 0), (1, 0), (0, 0), (0, 0), (0, 5), (0, 0)],
    2: [(0, 0), (1, 0), (0.5, 0), (0, 2.5), (0, 5), (0, 0)],
    3: [(0, 0), (1, 0.25), (0.5, 1.25), (0.25, 2.5), (1.25, 5), (0, 0)],
    4: [(0, 0), (1, 0.625), (0.5, 1.25), (0.625, 2.5), (1.25, 5), (0, 0)],
}


def test_q_iteration_reproduces_the_lecture_table(lesson_experiment):
    exp = lesson_experiment("cleaning-robot-q-iteration")
    iterates = run_to_end(exp)
    for it in iterates[:4]:
        np.testing.assert_allclose(it.theta, TABLE[it.k], atol=1e-12, err_msg=f"iteration {it.k}")
    # ℓ = 5 equals ℓ = 4: converged, delta exactly 0, and the run stops there (tol = 0).
    assert iterates[4].k == 5 and iterates[4].delta == 0.0 and len(iterates) == 5
    np.testing.assert_allclose(iterates[4].theta, TABLE[4])


def test_optimal_policy_and_values(lesson_experiment):
    exp = lesson_experiment("cleaning-robot-q-iteration")
    theta = run_to_end(exp)[-1].theta
    q = exp.q_function(theta)
    states = exp.system.states
    np.testing.assert_allclose(q(states).max(axis=1), [0, 1, 1.25, 2.5, 5, 0])
    policy = q.policy(states)[1:5, 0]  # interior states
    np.testing.assert_array_equal(policy, [-1, 1, 1, 1])


def test_greedy_rollout_reaches_the_trash(lesson_experiment):
    exp = lesson_experiment("cleaning-robot-q-iteration")
    ro = exp.evaluate(run_to_end(exp)[-1].theta)
    np.testing.assert_array_equal(ro.x[:5, 0], [2, 3, 4, 5, 5])
    assert ro.success and ro.time_to_goal_s == 3.0
    assert ro.discounted_return == 0.5**2 * 5
