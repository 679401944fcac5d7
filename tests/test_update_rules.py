"""Each update rule on a transition small enough to work out by hand (two states, two actions, one step), in
its readable form and compiled (lab/compiled/online.py compiles the same functions), and the operators the DP
and LQR lessons iterate, on matrices whose answer is known in closed form."""

import numpy as np
import pytest
import scipy.sparse as sp

from lab.algorithms import update_rules as rules
from lab.algorithms.lqr import discounted_gain, riccati_operator
from lab.algorithms.lspi import lstd_q
from lab.algorithms.q_iteration import bellman_backup
from lab.algorithms.td_control import q_learning_step

Q_X = np.array([1.0, 2.0])  # Q̂(x, ·): the action taken, u = 0, has the value 1
Q_NEXT = np.array([3.0, 5.0])  # Q̂(x′, ·): greedy value 5, the action u′ = 0 has 3
R, GAMMA = 0.5, 0.9


def compiled(name):
    from lab.compiled import online

    return getattr(online, name)


@pytest.mark.parametrize("form", ["readable", "compiled"])
def test_the_temporal_differences_of_q_learning_sarsa_and_td0(form):
    rule = (lambda name: getattr(rules, name)) if form == "readable" else compiled
    # Q-learning bootstraps on the best next action: 0.5 + 0.9 · 5 − 1 = 4.0
    assert rule("q_learning_td")(Q_X, 0, R, GAMMA, Q_NEXT) == pytest.approx(4.0)
    # SARSA on the action it takes next (u′ = 0): 0.5 + 0.9 · 3 − 1 = 2.2; from u = 1: 0.5 + 2.7 − 2 = 1.2
    assert rule("sarsa_td")(Q_X, 0, R, GAMMA, Q_NEXT, 0) == pytest.approx(2.2)
    assert rule("sarsa_td")(Q_X, 1, R, GAMMA, Q_NEXT, 0) == pytest.approx(1.2)
    # the critic's TD(0) error: 0.5 + 0.9 · 3 − 1 = 2.2
    assert rule("td_error")(1.0, R, GAMMA, 3.0) == pytest.approx(2.2)


@pytest.mark.parametrize("form", ["readable", "compiled"])
def test_the_critic_and_the_actor_step_along_the_features_of_x_the_actor_with_its_exploration(form):
    rule = (lambda name: getattr(rules, name)) if form == "readable" else compiled
    phi = np.array([0.25, 0.75])  # φ(x): two normalized RBFs
    # the critic: Δθ = α_c δ φ(x) = 0.1 · 2.2 · [0.25, 0.75]
    np.testing.assert_allclose([rule("critic_step")(0.1, 2.2, f) for f in phi], [0.055, 0.165])
    # the actor explored Δu = −0.4 and did better than expected (δ = 2.2): ϑ moves towards lower actions
    np.testing.assert_allclose([rule("actor_step")(0.5, 2.2, -0.4, f) for f in phi], [-0.11, -0.33])
    # worse than expected (δ = −1): away from the explored action
    np.testing.assert_allclose([rule("actor_step")(0.5, -1.0, -0.4, f) for f in phi], [0.05, 0.15])


def test_the_q_learning_step_is_alpha_times_its_temporal_difference():
    assert q_learning_step(Q_X, 0, R, Q_NEXT, GAMMA, 0.1) == pytest.approx(0.4)


def test_td0_on_a_batch_is_the_same_error_per_transition():
    np.testing.assert_allclose(rules.td_error(np.array([1.0, 2.0]), np.array([0.5, -1.0]), GAMMA,
                                              np.array([3.0, 0.0])), [2.2, -3.0])


def test_dqn_targets_come_from_the_target_network_and_an_ended_episode_does_not_bootstrap():
    q_target_next = np.array([[3.0, 5.0], [4.0, 1.0]])  # Q(x′, ·; w⁻) of two transitions
    y = rules.dqn_targets(np.array([1.0, 1.0]), 0.9, np.array([0.0, 1.0]), q_target_next)
    np.testing.assert_allclose(y, [1.0 + 0.9 * 5.0, 1.0])  # 5.5; the second ended: its reward only


def test_nfq_targets_are_costs_to_go_with_failure_the_largest_cost():
    q_next = np.array([[0.2, 0.1], [0.4, 0.3]])
    y = rules.nfq_targets(np.array([0.01, 0.01]), 0.95, np.array([False, True]), q_next)
    np.testing.assert_allclose(y, [0.01 + 0.95 * 0.1, 1.0])  # the cheaper next action; a failure costs 1


def test_the_bellman_backup_on_two_states_and_two_actions():
    """T(θ) = R + γ Φ′ max_u′ θ. State 0 moves to state 1 under both actions, state 1 stays; V(0) = 2, V(1) = 4."""
    theta = np.array([[1.0, 2.0], [4.0, 3.0]])  # (n = 2 states, m = 2 actions)
    phi_next = sp.csr_matrix(np.array([[0.0, 1.0], [0.0, 1.0], [0.0, 1.0], [0.0, 1.0]]))  # rows (action, state)
    rewards = np.array([[1.0, 0.0], [0.0, -1.0]])
    np.testing.assert_allclose(bellman_backup(theta, phi_next, rewards, 0.5),
                               [[1.0 + 0.5 * 4, 0.0 + 0.5 * 4], [0.0 + 0.5 * 4, -1.0 + 0.5 * 4]])


def test_the_riccati_operator_and_gain_of_a_scalar_system():
    """x′ = a x + b u, cost q x² + r u²: R(p) = q + γa²p − γ²a²b²p²/(r + γb²p), K = γabp/(r + γb²p)."""
    a, b, q, r, gamma, p = 1.2, 0.5, 1.0, 2.0, 0.9, 3.0
    A, B, Q, Rm, P = (np.array([[v]]) for v in (a, b, q, r, p))
    expected = q + gamma * a**2 * p - gamma**2 * a**2 * b**2 * p**2 / (r + gamma * b**2 * p)
    assert riccati_operator(P, A, B, Q, Rm, gamma)[0, 0] == pytest.approx(expected)
    assert discounted_gain(A, B, Rm, P, gamma)[0, 0] == pytest.approx(gamma * a * b * p / (r + gamma * b**2 * p))


def test_lstd_q_on_one_state_two_actions_solves_its_two_bellman_equations():
    """One feature φ = 1, two actions: θ_u = r_u + γ θ_h with h the next action; each action seen once, both
    followed by action 0: θ_0 = r_0 / (1 − γ), θ_1 = r_1 + γ θ_0."""
    F = np.array([[1.0], [1.0]])
    theta = lstd_q(F, F, np.array([0, 1]), np.array([0, 0]), np.array([1.0, 2.0]), 0.5, 2)
    np.testing.assert_allclose(np.ravel(theta), [2.0, 2.0 + 0.5 * 2.0])
