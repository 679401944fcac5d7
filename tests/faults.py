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
