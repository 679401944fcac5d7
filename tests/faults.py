"""Imported by the worker processes of tests/test_browser.py's server: one configuration fails mid-run.

The pendulum's fuzzy Q-iteration with γ = 0.901 raises a LinAlgError at its third iterate, as a numerical breakdown
in an algorithm would; every other run is untouched."""

import numpy as np

from lab.experiments import base

_real = base.Experiment.iterates


def _failing(self):
    for it in _real(self):
        if self.config.gamma == 0.901 and self.config.system == "pendulum" and it.k == 3:
            raise np.linalg.LinAlgError("singular matrix (injected)")
        yield it


base.Experiment.iterates = _failing


_real_run = base.Experiment.iterates  # with the failure above


def _slow(self):
    """γ = 0.902: the first iterate takes 3 s (a worker busy with one long step)."""
    if self.config.gamma == 0.902 and self.config.system == "pendulum":
        import time

        time.sleep(3.0)
    yield from _real_run(self)


base.Experiment.iterates = _slow
