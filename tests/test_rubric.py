"""The rubric's checks on evidence made by hand (no run, no recording): each passes what it should and says, in
one line, why it fails what it should fail. (tests/test_grading.py grades whole submissions; it is slow.)"""

from types import SimpleNamespace

import numpy as np

from lab.grading import rubric
from lab.systems import Pendulum

T = np.round(np.arange(0.0, 2.0 + 1e-9, 0.01), 2)


def evidence(arrives_s: float, hold_s: float = 0.5) -> SimpleNamespace:
    """The pendulum hanging (α = π) until `arrives_s`, upright (α = 0) from then on."""
    x = np.where((T >= arrives_s)[:, None], [0.0, 0.0], [np.pi, 0.0])
    evaluation = SimpleNamespace(goal_center=[0.0, 0.0], goal_radius=[0.1, 0.5], initial_state=[np.pi, 0.0],
                                 hold_s=hold_s)
    return SimpleNamespace(rollout=(T, x, np.zeros((len(T) - 1, 1))), config=SimpleNamespace(evaluation=evaluation),
                           system=Pendulum())


def test_time_to_goal_passes_an_arrival_in_time_and_names_a_late_one():
    assert rubric.within_time(evidence(1.0), seconds=1.5) is None
    assert rubric.within_time(evidence(1.0), seconds=1.0) is None  # on the limit: in time
    assert rubric.within_time(evidence(1.0), seconds=0.9) == "it reaches the goal region at 1.00 s, later than 0.9 s"


def test_reaching_the_goal_needs_the_hold_and_says_when_it_is_too_short():
    assert rubric.reaches_goal(evidence(1.0)) is None
    assert rubric.reaches_goal(evidence(1.8)) == ("the rollout enters the goal region at 1.80 s but holds it less "
                                                  "than 0.5 s")
    assert rubric.reaches_goal(evidence(5.0)).startswith("the rollout from [3.142, 0.0] ends outside the goal")


def test_matching_the_reference_allows_exactly_the_tolerance():
    ours = SimpleNamespace(params={"theta": np.zeros(3)}, summary={"iterations": 7})
    ev = SimpleNamespace(reference=ours, params={"theta": np.array([0.0, 0.0, 0.2])}, summary={"iterations": 7})
    assert rubric.matches_reference(ev, tol=0.2) is None
    assert rubric.matches_reference(ev, tol=0.1) == "final theta differs from the lab's by 0.2 (allowed 0.1)"
    ev.summary = {"iterations": 9}
    assert rubric.matches_reference(ev, tol=0.2) == "9 iterations where the lab's takes 7"
