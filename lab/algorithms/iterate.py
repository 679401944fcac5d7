"""The snapshot every algorithm yields."""

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class Iterate:
    """One iterate of an algorithm.

    k: iteration (or episode) index, starting at 1 for the first update.
    delta: the algorithm's own convergence measure (e.g. ||θ_k − θ_{k−1}||∞).
    theta: parameters, (n_features, n_actions) for discrete-action Q-approximators.
    P, K: value matrix and gain for the LQR family.
    diagnostics: a few named scalars (no arrays).
    label: what this iterate is about, when iterates are not one sequence (the approximator compared).
    values: the approximated function on a plotting grid, for models with no θ (local regression, MLP).
    trajectory: the states of the episode this iterate learned from (online learners), (T+1, n).
    """

    k: int
    delta: float
    theta: np.ndarray | None = None
    P: np.ndarray | None = None
    K: np.ndarray | None = None
    diagnostics: dict = field(default_factory=dict)
    label: str = ""
    values: np.ndarray | None = None
    trajectory: np.ndarray | None = None
