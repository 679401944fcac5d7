"""Fuzzy Q-iteration on the pendulum: contraction, convergence, swing-up."""

import numpy as np
from conftest import run_to_end


def test_contraction_towards_the_fixed_point(lesson_experiment):
    exp = lesson_experiment("pendulum-fuzzy-q-iteration", **{"algorithm.tol": 1e-9})
    iterates = run_to_end(exp)
    theta_star = iterates[-1].theta
    gamma = exp.config.gamma
    errors = np.array([np.abs(it.theta - theta_star).max() for it in iterates[:-1]])
    errors0 = np.abs(theta_star).max()  # θ_0 = 0
    previous = np.concatenate([[errors0], errors[:-1]])
    # ||θ_{ℓ+1} − θ*|| ≤ γ ||θ_ℓ − θ*|| (up to the fixed point's own error, ~ tol / (1 − γ)).
    slack = 1e-9 / (1 - gamma) * 2
    assert np.all(errors <= gamma * previous + slack)
    # and delta itself contracts too: delta_{ℓ+1} ≤ γ delta_ℓ
    deltas = np.array([it.delta for it in iterates])
    assert np.all(deltas[1:] <= gamma * deltas[:-1] * (1 + 1e-9))


def test_converges_and_swings_up(lesson_experiment):
    exp = lesson_experiment("pendulum-fuzzy-q-iteration")
    iterates = run_to_end(exp)
    last = iterates[-1]
    assert last.delta <= 1e-5
    # log(1e-5 / delta_1) / log(0.98) sweeps at most: about 670 for this problem (Drake: 675)
    assert 600 < last.k < 750
    ro = exp.evaluate(last.theta)
    assert ro.success, f"no swing-up: final state {ro.x[-1]}"
    assert 0.5 < ro.time_to_goal_s < 2.0
    np.testing.assert_allclose(ro.x[0], [-np.pi, 0])


def test_q_at_the_centers_satisfies_the_projected_bellman_equation(lesson_experiment):
    from lab.algorithms.q_iteration import bellman_backup, transition_model

    exp = lesson_experiment("pendulum-fuzzy-q-iteration", **{"algorithm.tol": 1e-10})
    theta = run_to_end(exp)[-1].theta
    phi_next, R = transition_model(exp.problem, exp.basis)
    np.testing.assert_allclose(bellman_backup(theta, phi_next, R, exp.config.gamma), theta, atol=1e-8)


def test_too_small_a_discount_does_not_swing_up(lesson_experiment):
    """The lesson's claim: at γ = 0.975 the horizon is too short for the swing-up."""
    exp = lesson_experiment("pendulum-fuzzy-q-iteration", gamma=0.975)
    assert not exp.evaluate(run_to_end(exp)[-1].theta).success
