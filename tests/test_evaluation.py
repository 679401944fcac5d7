import numpy as np

from lab.evaluation import GoalRegion, time_to_goal


def test_time_to_goal_is_the_last_entry_into_the_region():
    t = np.arange(6) * 0.5
    assert time_to_goal(t, np.array([0, 1, 0, 1, 1, 1], bool)) == 1.5
    assert time_to_goal(t, np.array([1, 1, 1, 1, 1, 1], bool)) == 0.0
    assert time_to_goal(t, np.array([1, 1, 1, 1, 1, 0], bool)) is None


def test_goal_region_wraps_angles():
    goal = GoalRegion(np.zeros(2), np.array([0.3, 3.0]), (True, False))
    inside = goal.contains(np.array([[2 * np.pi - 0.1, 0.0], [0.31, 0.0], [0.0, 3.1], [-0.29, -2.9]]))
    np.testing.assert_array_equal(inside, [True, False, False, True])
