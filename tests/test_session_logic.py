"""The page's change handling, without a browser: staged control values are applied one by one."""

from lab.lessons import resolve
from lab.ui.session import merge_changes

LESSON = resolve("pendulum-fuzzy-q-iteration")


def test_a_bad_value_does_not_swallow_a_good_one_staged_with_it():
    accepted, config, errors = merge_changes(LESSON, {}, {"algorithm.tol": -1, "gamma": 0.97})
    assert config.gamma == 0.97 and config.algorithm.tol == 1e-5
    assert accepted == {"gamma": 0.97}
    assert set(errors) == {"algorithm.tol"} and errors["algorithm.tol"].startswith("algorithm.tol:")


def test_only_bad_values_start_nothing_and_keep_the_accepted_overrides():
    accepted, config, errors = merge_changes(LESSON, {"gamma": 0.95}, {"gamma": 1.5})
    assert config is None and accepted == {"gamma": 0.95}
    assert errors["gamma"] == ("gamma: must lie in [0.5, 0.999] on this page (got 1.5; `lab run` takes the field's "
                               "full range)")
    _, config, errors = merge_changes(LESSON, {}, {"gamma": 1.0})  # 1 is allowed for LQR only, and not on this page
    assert config is None and errors["gamma"].startswith("gamma: must lie in [0.5, 0.999] on this page (got 1;")


def test_the_page_cap_is_checked_against_the_whole_grid():
    accepted, config, errors = merge_changes(LESSON, {"approximator.grid": [301, 21]}, {"approximator.grid": [301, 301]})
    assert config is None and "allows at most 50000" in errors["approximator.grid"]
    _, config, errors = merge_changes(LESSON, {}, {"approximator.grid": [101, 51], "reward.r": 2.0})
    assert not errors and config.approximator.grid == [101, 51] and config.reward.r == 2.0
