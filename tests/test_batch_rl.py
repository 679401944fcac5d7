"""LSPI and fitted Q-iteration swing the pendulum up from [−π, 0] for at least 8 of 10 seeds.

Choices that make this robust (see the lessons' pages): bang-bang actions [−3, 3]
(with the lecture's [−3, 0, 3], u = 0 at the bottom is within the approximation error
of the best action and the pendulum often stays down), 7500 uniform transitions,
15 × 9 normalized RBFs of width 1 grid spacing, ties to the first action.
"""

import pytest
from conftest import run_to_end


@pytest.mark.slow
@pytest.mark.parametrize("lesson_id", ["pendulum-lspi", "pendulum-fitted-q-iteration"])
def test_swing_up_for_most_seeds(lesson_experiment, lesson_id):
    wins = []
    for seed in range(10):
        exp = lesson_experiment(lesson_id, seed=seed)
        ro = exp.evaluate(run_to_end(exp)[-1].theta)
        wins.append(ro.success)
    assert sum(wins) >= 8, f"{lesson_id}: swung up for {sum(wins)} of 10 seeds: {wins}"


def test_lspi_settles_within_a_few_iterations(lesson_experiment):
    exp = lesson_experiment("pendulum-lspi", seed=3)
    iterates = run_to_end(exp)
    assert iterates[-1].delta <= exp.config.algorithm.tol and iterates[-1].k <= 15
    assert iterates[-1].diagnostics["policy_changes"] == 0


@pytest.mark.slow
def test_lspi_with_zero_action_gets_stuck_at_the_bottom_for_some_seeds(lesson_experiment):
    """The lessons' claim: with [−3, 0, 3] the greedy action at the bottom is often u = 0 (5 of 10 seeds)."""
    stuck = 0
    for seed in range(10):
        exp = lesson_experiment("pendulum-lspi", seed=seed, actions=[-3, 0, 3])
        theta = run_to_end(exp)[-1].theta
        stuck += int(exp.q_function(theta).policy([[-3.141592653589793, 0.0]])[0, 0] == 0)
    assert stuck >= 3
