import numpy as np

from lab.algorithms.evaluation import GoalRegion, discounted_return, time_to_goal


def test_the_discounted_return_leaves_the_first_reward_undiscounted():
    """Σ γᵗ r_t: 1 + 0.5 · 2 + 0.25 · 3 = 2.75, for one rollout and row by row for several."""
    assert discounted_return(np.array([1.0, 2.0, 3.0]), 0.5) == 2.75
    np.testing.assert_allclose(discounted_return(np.array([[1.0, 2.0, 3.0], [0.0, 0.0, 4.0]]), 0.5), [2.75, 1.0])


def test_time_to_goal_is_the_last_entry_into_the_region():
    t = np.arange(6) * 0.5
    assert time_to_goal(t, np.array([0, 1, 0, 1, 1, 1], bool)) == 1.5
    assert time_to_goal(t, np.array([1, 1, 1, 1, 1, 1], bool)) == 0.0
    assert time_to_goal(t, np.array([1, 1, 1, 1, 1, 0], bool)) is None


def test_goal_region_wraps_angles():
    goal = GoalRegion(np.zeros(2), np.array([0.3, 3.0]), (True, False))
    inside = goal.contains(np.array([[2 * np.pi - 0.1, 0.0], [0.31, 0.0], [0.0, 3.1], [-0.29, -2.9]]))
    np.testing.assert_array_equal(inside, [True, False, False, True])


def _iterates(lesson_id: str, count: int, overrides=None, stride: int = 1):
    from itertools import islice

    from lab.experiments import make_experiment
    from lab.lessons import resolve

    exp = make_experiment(resolve(lesson_id).experiment_config(overrides or {}))
    return exp, list(islice(exp.iterates(), 0, count * stride, stride))


import pytest  # noqa: E402


@pytest.mark.parametrize("lesson_id, overrides, stride", [
    ("pendulum-fuzzy-q-iteration", {}, 60),                                   # interpolation: local weights
    ("cleaning-robot-q-iteration", {}, 1),                                    # tabular
    ("pendulum-fitted-q-iteration", {"samples": 2000}, 1),                    # RBF: dense features
    ("pendulum-actor-critic", {}, 5),                                       # the default: a policy per row
    ("pendulum-lqr-balance", {}, 1),
    ("acrobot-reward-design", {"approximator.grid": [5, 5, 5, 5]}, 20),      # a 4-D plant
])
def test_snapshots_rolled_out_together_equal_their_single_rollouts(lesson_id, overrides, stride):
    """A run rolls its snapshot iterates out in one batch; each row must be bitwise the rollout alone."""
    exp, its = _iterates(lesson_id, 6, overrides, stride)
    exp.compiled_rollouts = False  # the readable rollouts (tests/test_compiled.py checks the compiled ones)
    together = exp.evaluate_iterates(its)
    for it, ro in zip(its, together):
        alone = exp.evaluate_iterate(it)
        for name in ("x", "u", "r"):
            np.testing.assert_array_equal(getattr(ro, name), getattr(alone, name))
        assert (ro.discounted_return, ro.success, ro.time_to_goal_s) == \
            (alone.discounted_return, alone.success, alone.time_to_goal_s)
    if lesson_id == "pendulum-fuzzy-q-iteration":  # six different policies, not one compared with itself
        assert len({ro.discounted_return for ro in together}) == 6
