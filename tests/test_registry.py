"""The registries are the single source of names: a new plant and a new algorithm are one registration each.

The toy plant and the toy algorithm below touch no file of the lab: they register themselves, a lesson
names them, and the lesson runs headless to a recorded, evaluated result.
"""

import itertools
import json
import pickle
import tomllib
from dataclasses import dataclass

import numpy as np
import pytest
from pydantic import Field

from lab import systems
from lab.algorithms.iterate import Iterate
from lab.common.settings import Settings
from lab.experiments import EXPERIMENTS
from lab.lessons import all_lessons, load, resolve
from lab.runs.runner import run_lesson
from lab.spec import registry
from lab.spec.config import ConfigError, choices, field_paths, make_config, reads
from lab.systems.base import Plant


@dataclass(frozen=True)
class ToyChain(Plant):
    """Five cells 0 … 4; the input moves the state by −1, 0 or +1 (clipped); reward −(x − 4)² − r u²."""

    dt: float = 1.0
    name = "toy_chain"
    state_names = ("x",)
    input_names = ("u",)
    x_low = np.array([0.0])
    x_high = np.array([4.0])
    u_low = np.array([-1.0])
    u_high = np.array([1.0])

    def step(self, x, u):
        return np.clip(x + np.clip(u, -1, 1), 0, 4)

    def reward(self, kind, q=(1.0,), r=1.0):
        if kind != "quadratic":
            raise ValueError(f"toy_chain has no reward {kind!r}; allowed: ['quadratic']")
        return lambda x, u, x_next: -q[0] * (x[:, 0] - 4.0) ** 2 - r * u[:, 0] ** 2


def toy_value_iteration(problem, basis):
    """Q_{k+1}(x, u) = ρ(x, u) + γ max_u' Q_k(f(x, u), u') on the tabular grid, by enumeration."""
    x = basis.centers
    q = np.zeros((len(x), problem.n_actions))
    k = 0
    while True:
        q_next = np.empty_like(q)
        for j, a in enumerate(problem.actions):
            xn, r = problem.transition(x, np.tile(a, (len(x), 1)))
            q_next[:, j] = r + problem.gamma * q[np.rint(xn[:, 0]).astype(int)].max(axis=1)
        delta, q, k = float(np.abs(q_next - q).max()), q_next, k + 1
        yield Iterate(k=k, delta=delta, theta=q.copy())


LESSON = '''title = "A toy chain"
summary = "A plant and an algorithm registered by a test."

[config]
system = "toy_chain"
gamma = 0.5
actions = [-1.0, 0.0, 1.0]

[config.algorithm]
name = "toy_value_iteration"
tol = 1e-9

[config.approximator]
type = "tabular"
grid = [5]

[config.reward]
q = [1.0]
r = 0.1

[config.evaluation]
initial_state = [0.0]
duration_s = 6.0
goal_center = [4.0]
goal_radius = [0.5]
hold_s = 1.0
'''


@pytest.fixture
def toy():
    systems.PLANTS.add(ToyChain)
    registry.ALGORITHMS.add(registry.Algorithm(
        "toy_value_iteration", registry.DP, lambda exp, rng: toy_value_iteration(exp.problem, exp.basis),
        bases=("tabular",), doc="exact value iteration by enumeration (a test's)"))
    try:
        yield
    finally:
        registry.ALGORITHMS.remove("toy_value_iteration")
        systems.PLANTS.remove("toy_chain")


def test_a_plant_and_an_algorithm_added_through_the_registries_run_a_lesson(toy, tmp_path):
    path = tmp_path / "90-toy-chain.toml"
    path.write_text(LESSON)
    lesson = load(path)
    run = run_lesson(lesson.id, lesson.experiment_config(), tmp_path / "run", show_progress=False)
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["algorithm"] == "toy_value_iteration" and summary["converged"]
    # From 0 the greedy policy steps +1 each second: x = 4 at t = 4 s, then stays (hold 1 s within 6 s).
    assert summary["evaluation"]["success"] and summary["evaluation"]["time_to_goal_s"] == 4.0
    theta = np.load(tmp_path / "run" / "params.npz")["theta"]
    assert theta.shape == (5, 3) and np.all(theta.argmax(axis=1)[:4] == 2)  # +1 below the goal
    # Q*(4, 0) = 0 (at the goal, no input); Q*(3, +1) = −1 − 0.1 + γ · 0 = −1.1.
    assert theta[4, 1] == pytest.approx(0.0, abs=1e-9) and theta[3, 2] == pytest.approx(-1.1, abs=1e-9)
    assert run.recording.exists() and run.recording.stat().st_size > 0


def test_the_config_takes_its_names_from_the_registries(toy):
    assert "toy_value_iteration" in choices("algorithm.name") and "toy_chain" in choices("system")
    with pytest.raises(ConfigError, match=r"algorithm.name: unknown algorithm \(did you mean 'fuzzy_q_iteration'\?\); "
                                          r"allowed: .*lspi.* \(got 'fuzy_q_iteration'\)$"):
        make_config({"system": "pendulum", "algorithm": {"name": "fuzy_q_iteration"}})
    with pytest.raises(ConfigError, match="system: unknown plant .*got 'pendulumm'"):
        make_config({"system": "pendulumm", "algorithm": {"name": "fuzzy_q_iteration"}})


def test_what_an_algorithm_needs_is_declared_by_its_entry_not_tested_by_name():
    hdp = resolve("aircraft-hdp")
    hdp.experiment_config()  # on a linear plant
    with pytest.raises(ConfigError, match="algorithm.name: hdp needs a linear plant"):
        hdp.experiment_config({"system": "pendulum"})
    with pytest.raises(ConfigError, match="approximator.type: fuzzy_q_iteration needs interpolation"):
        make_config({"system": "pendulum", "algorithm": {"name": "fuzzy_q_iteration"},
                     "approximator": {"type": "rbf"}})


def test_every_algorithm_has_an_experiment_and_a_view_and_every_lesson_view_exists():
    from lab.ui.views import VIEWS

    for name, spec in registry.ALGORITHMS.items():
        assert spec.experiment_key in EXPERIMENTS, name
        assert spec.view in VIEWS, name
    for lesson in all_lessons():
        assert lesson.view is None or lesson.view in VIEWS, lesson.id


def test_a_lesson_with_an_unknown_view_is_refused_by_name():
    from lab.ui.views import view_for

    bad = resolve("pendulum-fuzzy-q-iteration").model_copy(update={"view": "holodeck"})
    with pytest.raises(ValueError, match="view 'holodeck' is not a view of the page; allowed: state_space"):
        view_for(None, bad, bad.experiment_config())


class ToySettings(Settings):
    """The toy algorithm's own option: how many sweeps it makes."""

    section = "toy"

    sweeps: int = Field(3, ge=1, le=9, description="sweeps of value iteration")


@pytest.fixture
def toy_with_settings(toy):
    def sweeps(exp, rng):
        return itertools.islice(toy_value_iteration(exp.problem, exp.basis), exp.config.toy.sweeps)
    registry.ALGORITHMS.add(registry.Algorithm("toy_sweeps", registry.DP, sweeps, bases=("tabular",),
                                               settings=(ToySettings,), doc="a few sweeps (a test's)"))
    try:
        yield
    finally:
        registry.ALGORITHMS.remove("toy_sweeps")


def test_an_algorithm_brings_its_own_settings_section_without_an_edit_of_the_config(toy_with_settings, tmp_path):
    data = tomllib.loads(LESSON)["config"]
    data["algorithm"]["name"] = "toy_sweeps"
    config = make_config(data, {"toy.sweeps": 2})
    assert config.toy.sweeps == 2 and "toy.sweeps" in field_paths()
    assert pickle.loads(pickle.dumps(config)) == config  # as a worker receives it
    with reads() as read:
        run_lesson("90-toy-sweeps", config, tmp_path / "run", show_progress=False)
    assert "toy.sweeps" in read
    assert len(json.loads((tmp_path / "run" / "summary.json").read_text())["history"]) == 2
    with pytest.raises(ConfigError, match=r"^toy.sweeps: Input should be less than or equal to 9 \(got 10\)$"):
        make_config(data, {"toy.sweeps": 10})
    registry.ALGORITHMS.remove("toy_sweeps")
    with pytest.raises(ConfigError, match="unknown key 'toy.sweeps'"):
        make_config(tomllib.loads(LESSON)["config"], {"toy.sweeps": 2})


def test_two_models_for_one_section_are_refused_by_name(toy_with_settings):
    class Other(Settings):
        section = "toy"

    registry.ALGORITHMS.add(registry.Algorithm("toy_other", registry.DP, lambda exp, rng: iter(()),
                                               settings=(Other,)))
    try:
        with pytest.raises(ValueError, match="section 'toy' is claimed by ToySettings and Other"):
            make_config(tomllib.loads(LESSON)["config"])
    finally:
        registry.ALGORITHMS.remove("toy_other")
