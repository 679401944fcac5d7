"""Algorithms: one file each, every one a generator of Iterate snapshots."""

from lab.algorithms import (
    fitted_q_iteration,
    function_approximation,
    fuzzy_q_iteration,
    lspi,
    q_iteration,
)
from lab.algorithms.iterate import Iterate

ALGORITHMS = {
    "q_iteration": q_iteration.run,
    "fuzzy_q_iteration": fuzzy_q_iteration.run,
    "fitted_q_iteration": fitted_q_iteration.run,
    "lspi": lspi.run,
    "function_approximation": function_approximation.run,
}

__all__ = ["ALGORITHMS", "Iterate"]
