"""What the online learners share: the environment they interact with, schedules, ε-greedy, a replay buffer.

The learners see the plant only through `Environment`: `reset(rng)` draws a start from the
lesson's initial-state distribution, `step(x, u)` returns the next state and `reward(x, u)` the
reward, one state at a time in plain floats (the inner loop of online learning is sequential). `compiled`, when
the plant has a compiled step, lets a learner run whole episodes compiled (lab/compiled/online.py).
"""

from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

import numpy as np
from pydantic import Field

from lab.common.settings import Settings


class OnlineSettings(Settings):
    """Online learners: one iterate per episode (algorithm.max_iter = the number of episodes)."""

    section = "online"

    episode_s: float = Field(3.0, gt=0, le=600, description="length of an episode, s")
    start: Literal["uniform", "fixed"] = Field(
        "uniform", description="episodes start uniformly over the state box, or at evaluation.initial_state")
    alpha: float = Field(0.3, gt=0, le=10, description="step size α of the first episode")
    alpha_decay: float = Field(0.995, gt=0, le=1, description="α_k = α · decay^k")
    epsilon: float = Field(1.0, ge=0, le=1, description="exploration rate ε of the first episode")
    epsilon_decay: float = Field(0.99, gt=0, le=1, description="ε_k = max(ε_min, ε · decay^k)")
    epsilon_min: float = Field(0.05, ge=0, le=1, description="floor of the exploration rate")
    replay: bool = Field(False, description="experience replay (Q-learning, SARSA): a mini-batch of old transitions "
                         "per step")
    replay_batch: int = Field(32, ge=1, le=4096, description="transitions replayed after each step")
    sigma: float = Field(0.5, gt=0, le=100, description="Gaussian exploration noise σ of the action "
                         "(actor-critic, REINFORCE)")
    alpha_critic: float = Field(1.0, gt=0, le=100, description="critic step size α_c (actor-critic)")
    alpha_actor: float = Field(0.02, gt=0, le=100, description="actor step size α_a (actor-critic)")
    decision_steps: int = Field(1, ge=1, le=100, description="plant samples each action is held for "
                                "(the learner's control period is this × Ts)")
    batch: int = Field(100, ge=2, le=100_000, description="episodes per REINFORCE gradient step")
    baseline: bool = Field(True, description="subtract the other episodes' mean return (REINFORCE)")



@dataclass(frozen=True)
class Environment:
    reset: Callable[[np.random.Generator], tuple]
    step: Callable[[tuple, object], tuple]
    reward: Callable[[tuple, object], float]
    steps: int  # per episode
    u_low: float = -np.inf
    u_high: float = np.inf
    compiled: tuple | None = None  # (plant constants, hold, reward q, reward r) for lab/compiled/online.py, if any


@dataclass(frozen=True)
class Schedule:
    """value_k = max(final, initial · decay^k) for episode k = 0, 1, …"""

    initial: float
    decay: float = 1.0
    final: float = 0.0

    def __call__(self, k: int) -> float:
        return max(self.final, self.initial * self.decay**k)


def epsilon_greedy(q: np.ndarray, epsilon: float, rng: np.random.Generator) -> int:
    """A uniformly random action with probability ε, else the greedy one (lowest index on ties)."""
    if rng.random() < epsilon:
        return int(rng.integers(len(q)))
    return int(np.argmax(q))


class ReplayBuffer:
    """Transitions of a local basis (active columns and weights of x and x', the action taken in x and, for SARSA,
    the one chosen then in x'), sampled uniformly in mini-batches."""

    def __init__(self, capacity: int, active: int):
        self.cols = np.zeros((capacity, active), np.int64)
        self.w = np.zeros((capacity, active))
        self.u = np.zeros(capacity, np.int64)
        self.r = np.zeros(capacity)
        self.cols_next = np.zeros((capacity, active), np.int64)
        self.w_next = np.zeros((capacity, active))
        self.u_next = np.zeros(capacity, np.int64)
        self.capacity, self.size, self.head = capacity, 0, 0

    def add(self, cols, w, u: int, r: float, cols_next, w_next, u_next: int = 0) -> None:
        i = self.head
        self.cols[i], self.w[i], self.u[i], self.r[i], self.cols_next[i], self.w_next[i] = cols, w, u, r, cols_next, w_next
        self.u_next[i] = u_next
        self.head = (i + 1) % self.capacity
        self.size = min(self.size + 1, self.capacity)

    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray:
        return rng.integers(self.size, size=n)
