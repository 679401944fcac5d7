"""A discrete-action control problem: plant, reward, discount and action set (pure numpy)."""

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np


@dataclass(frozen=True)
class Transitions:
    """A batch of samples (x, u, r, x'), with u as an index into the action set."""

    x: np.ndarray  # (N, n)
    u: np.ndarray  # (N,) action indices
    r: np.ndarray  # (N,)
    x_next: np.ndarray  # (N, n)

    def __len__(self) -> int:
        return len(self.r)


@dataclass(frozen=True, eq=False)
class Problem:
    system: Any  # a Plant (lab/systems/base.py), or a stand-in in the tests
    reward: Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]
    gamma: float
    actions: np.ndarray  # (m, n_u)

    @property
    def n_actions(self) -> int:
        return len(self.actions)

    def transition(self, x: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(x', r) = (f(x, u), ρ(x, u, x')) for a batch of states and actions."""
        x_next = self.system.step(x, u)
        return x_next, self.reward(x, u, x_next)

    def transitions_from(self, x: np.ndarray, u_index: np.ndarray) -> Transitions:
        x_next, r = self.transition(x, self.actions[u_index])
        return Transitions(x, u_index, r, x_next)

    def sample_transitions(self, n: int, rng: np.random.Generator) -> Transitions:
        """n transitions from states uniform over the state box and actions uniform over the set."""
        x = rng.uniform(self.system.x_low, self.system.x_high, size=(n, len(self.system.x_low)))
        u_index = rng.integers(self.n_actions, size=n)
        return self.transitions_from(x, u_index)
