import numpy as np
import pytest

from lab.experiment import Experiment
from lab.lessons import resolve


def run_to_end(exp: Experiment):
    """Consume an experiment's iterates with its own stopping rule; return the list of iterates."""
    out = []
    for it in exp.iterates():
        out.append(it)
        if exp.done(it):
            break
    return out


@pytest.fixture
def lesson_experiment():
    def make(lesson_id: str, **overrides) -> Experiment:
        return Experiment(resolve(lesson_id).experiment_config(overrides))

    return make


@pytest.fixture
def rng():
    return np.random.default_rng(12345)
