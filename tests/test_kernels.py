"""The algorithms' kernels on arrays small enough to compute by hand (in the style of rlax's tests).

Each expected value below is worked out in the comment beside it, not by calling the lab's code.
"""

import numpy as np
import pytest

from lab.algorithms import fitted_q_iteration, lspi, td_control
from lab.algorithms.evaluation import GoalRegion, evaluate, time_to_goal
from lab.algorithms.online import Environment, Schedule
from lab.algorithms.problem import Problem, Transitions
from lab.algorithms.reinforce import score_function_gradient
from lab.approximators import Grid, Tabular


class ScriptedRng:
    """Stands in for np.random.Generator in ε-greedy: `random()` and `integers(n)` return scripted values."""

    def __init__(self, randoms, integers):
        self.randoms, self.integers_ = list(randoms), list(integers)

    def random(self):
        return self.randoms.pop(0)

    def integers(self, n):
        return self.integers_.pop(0)


class OneHot:
    """States 0, 1, 2, … as one-hot features (what `weights_one` of a local basis returns: columns, weights)."""

    def __init__(self, n: int):
        self.n_features = n
        self.centers = None

    def weights_one(self, x):
        return [int(x[0])], [1.0]


def chain_env(steps: int) -> Environment:
    """0 → 1 → 2 whatever the action; reward 1 for action 1 in state 1, else 0."""
    return Environment(reset=lambda rng: (0.0,), step=lambda x, u: (x[0] + 1.0,),
                       reward=lambda x, u: 1.0 if (x[0] == 1.0 and u == 1.0) else 0.0, steps=steps)


def two_episodes(on_policy: bool, rng) -> np.ndarray:
    learner = td_control.run(chain_env(2), OneHot(3), np.array([[0.0], [1.0]]), 0.9, Schedule(0.5), Schedule(0.5),
                             rng, on_policy=on_policy)
    next(learner)
    return next(learner).theta


def test_q_learning_bootstraps_on_the_max_and_sarsa_on_the_action_it_takes():
    # Episode 1, both: u = 0 at x = 0, then u = 1 at x = 1 (reward 1): θ[1, 1] = 0 + 0.5 · (1 − 0) = 0.5.
    # Episode 2 at x = 0 with u = 0, reward 0, x' = 1 where Q̂(1, ·) = (0, 0.5):
    #   Q-learning: target max = 0.5, θ[0, 0] = 0.5 · 0.9 · 0.5 = 0.225; then at x = 1 the greedy u = 1 (Q̂ = 0.5):
    #               θ[1, 1] = 0.5 + 0.5 · (1 − 0.5) = 0.75.
    #   SARSA picks u' = 0 at x' = 1 (scripted), target Q̂(1, 0) = 0: θ[0, 0] stays 0; then u = 0 at x = 1
    #               (reward 0, target 0): θ[1, 0] stays 0, θ[1, 1] stays 0.5.
    q = two_episodes(False, ScriptedRng([0.9, 0.1, 0.9, 0.9, 0.9, 0.9], [1]))
    sarsa = two_episodes(True, ScriptedRng([0.9, 0.1, 0.9, 0.9, 0.1, 0.9], [1, 0]))
    np.testing.assert_allclose(q, [[0.225, 0.0], [0.0, 0.75], [0.0, 0.0]])
    np.testing.assert_allclose(sarsa, [[0.0, 0.0], [0.0, 0.5], [0.0, 0.0]])


def test_each_step_reads_the_q_values_after_the_previous_update():
    # One state that loops to itself, α = 1, γ = 0.5, reward 1 for action 0, greedy (ε = 0).
    # Step 1: target 0, δ = 1 → θ = 1.  Step 2 reads Q̂(x, 0) = 1 (after the update): δ = 1 + 0.5 · 1 − 1 = 0.5,
    # θ = 1.5. (With the value read before the update, δ would be 1.5 and θ = 2.5.)
    env = Environment(reset=lambda rng: (0.0,), step=lambda x, u: (0.0,),
                      reward=lambda x, u: 1.0 if u == 0.0 else 0.0, steps=2)
    it = next(td_control.run(env, OneHot(1), np.array([[0.0], [1.0]]), 0.5, Schedule(1.0), Schedule(0.0),
                             ScriptedRng([0.9] * 3, [])))
    np.testing.assert_allclose(it.theta, [[1.5, 0.0]])


def tabular_problem(n_actions: int = 2, gamma: float = 0.5) -> tuple[Problem, Tabular]:
    basis = Tabular(Grid(np.array([0.0]), np.array([1.0]), (2,)))  # states 0 and 1
    actions = np.arange(n_actions, dtype=float)[:, None]
    return Problem(None, None, gamma, actions), basis


def test_lstd_q_solves_the_per_sample_sums():
    problem, basis = tabular_problem(gamma=0.5)
    x = np.array([[0.0], [0.0], [1.0], [1.0], [0.0]])
    u = np.array([0, 1, 0, 1, 0])
    x_next = np.array([[1.0], [0.0], [1.0], [0.0], [0.0]])
    r = np.array([1.0, 0.0, 2.0, -1.0, 0.5])
    h_next = np.array([1, 0, 0, 1, 0])
    phi = lambda s, a: np.kron(np.eye(2)[a], np.eye(2)[int(s)])  # noqa: E731  φ(x, u_j) = e_j ⊗ φ(x)
    A = sum(np.outer(phi(x[i, 0], u[i]), phi(x[i, 0], u[i]) - 0.5 * phi(x_next[i, 0], h_next[i])) for i in range(5))
    b = sum(phi(x[i, 0], u[i]) * r[i] for i in range(5))
    F, F_next = basis.features(x).toarray(), basis.features(x_next).toarray()
    theta = lspi.lstd_q(F, F_next, u, h_next, r, 0.5, 2)
    np.testing.assert_allclose(theta.T.ravel(), np.linalg.solve(A, b), atol=1e-12)


def test_fitted_q_iteration_regresses_r_plus_gamma_max_next():
    # Tabular, no ridge: θ_1(x, u) = mean of r over the samples of (x, u); θ_2 adds γ max_u' θ_1(x', u').
    problem, basis = tabular_problem(gamma=0.5)
    data = Transitions(x=np.array([[0.0], [0.0], [1.0], [0.0], [1.0]]), u=np.array([0, 0, 1, 1, 0]),
                       r=np.array([1.0, 3.0, 4.0, -2.0, 0.0]), x_next=np.array([[1.0], [1.0], [1.0], [0.0], [0.0]]))
    its = fitted_q_iteration.run(problem, basis, data, ridge=0.0)
    theta1, theta2 = next(its).theta, next(its).theta
    np.testing.assert_allclose(theta1, [[2.0, -2.0], [0.0, 4.0]], atol=1e-9)  # (1 + 3)/2, −2, 0, 4
    # x' = 1 has max θ_1 = 4, x' = 0 has max θ_1 = 2:
    # (0, 0): ((1 + 2) + (3 + 2)) / 2 = 4;  (0, 1): −2 + 1 = −1;  (1, 1): 4 + 2 = 6;  (1, 0): 0 + 1 = 1
    np.testing.assert_allclose(theta2, [[4.0, -1.0], [1.0, 6.0]], atol=1e-9)


def test_time_to_goal_is_the_start_of_the_final_stay_and_success_needs_the_whole_hold():
    t = np.arange(6) * 0.5  # 0 … 2.5 s
    assert time_to_goal(t, np.array([0, 1, 0, 1, 1, 1], bool)) == 1.5  # entered for good at 1.5 s
    assert time_to_goal(t, np.array([1, 1, 1, 1, 1, 1], bool)) == 0.0
    assert time_to_goal(t, np.array([0, 1, 1, 1, 1, 0], bool)) is None  # ends outside

    class Walker:  # x_{k+1} = x_k + 1 each 0.5 s
        dt = 0.5

        def step(self, x, u):
            return x + 1.0

    goal = GoalRegion(np.array([4.0]), np.array([1.0]))  # x ∈ [3, 5]: x = 3 at t = 1.5 s, x = 5 at 2.5 s
    reward = lambda x, u, xn: np.zeros(len(x))  # noqa: E731
    policy = lambda x: np.zeros((len(x), 1))  # noqa: E731
    held = evaluate(Walker(), policy, reward, [0.0], 2.5, 0.9, goal, hold_s=1.0)
    assert held.time_to_goal_s == 1.5 and held.success  # inside for the last 1.0 s (1.5 … 2.5)
    short = evaluate(Walker(), policy, reward, [0.0], 2.5, 0.9, goal, hold_s=1.5)
    assert short.time_to_goal_s == 1.5 and not short.success  # 1.0 s inside is less than the 1.5 s asked


class FixedNoise:
    """standard_normal returns scripted arrays (one per time step)."""

    def __init__(self, draws):
        self.draws = list(draws)

    def standard_normal(self, shape):
        return np.asarray(self.draws.pop(0), float).reshape(shape)


@pytest.mark.parametrize("baseline", [True, False])
def test_reinforce_subtracts_the_other_episodes_mean_return(baseline):
    # Scalar plant x' = x (step) with reward u, one step, γ = 1, σ = 1, K = 0, three episodes from x = 1, 2, 3:
    # u_i = −K x_i + σ ε_i = ε_i = (1, −1, 2), R = u = (1, −1, 2), and the score of the Gaussian policy
    # ∇_K log π(u | x) = −(u + K x) x / σ² = −ε_i x_i / σ = (−1, 2, −6).
    # Leave-one-out baselines b_i = (ΣR − R_i)/2 = (0.5, 1.5, 0); ĝ = mean(score_i (R_i − b_i)).
    x0 = np.array([[1.0], [2.0], [3.0]])
    g, R, _ = score_function_gradient(np.zeros((1, 1)), lambda x, u: x, lambda x, u, xn: u[:, 0], x0, 1, 1.0, 1.0,
                                      FixedNoise([[1.0, -1.0, 2.0]]), baseline)
    np.testing.assert_allclose(R, [1.0, -1.0, 2.0])
    b = np.array([0.5, 1.5, 0.0]) if baseline else np.zeros(3)
    expected = np.mean(np.array([-1.0, 2.0, -6.0]) * (R - b))  # baseline: −(0.5 + 5 + 12)/3; none: −(1 + 2 + 12)/3
    np.testing.assert_allclose(g, [[expected]])
    assert expected == pytest.approx(-17.5 / 3 if baseline else -5.0)
