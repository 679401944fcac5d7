"""Deep Q-network (DQN): Q-learning with a neural network, a replay memory and a target network.

One network maps the state to a value per action, Q(x, ·; w). Every step the agent acts ε-greedily in it
(ε falling linearly per step), stores (x, u, r, x′, ended) in the replay memory, and takes one Adam step on a
mini-batch B drawn uniformly from it:

    y = r + γ (1 − ended) max_b Q(x′, b; w⁻),        w ← w − α ∇_w  mean_B huber(Q(x, u; w) − y),

where w⁻ is the target network, copied from w every `target_every` steps (the clipped error term of the source is
the Huber loss). An episode cut at max_steps is not an end (its last target still bootstraps). Sources:
V. Mnih et al., "Playing Atari with deep reinforcement learning", NIPS Deep Learning Workshop, 2013 (the replay
memory); V. Mnih et al., "Human-level control through deep reinforcement learning", Nature 518, 2015 (the target
network and the clipped error).
"""

from collections.abc import Iterator
from dataclasses import dataclass
from typing import Annotated

import numpy as np
from pydantic import Field

from lab.algorithms.iterate import Iterate
from lab.algorithms.update_rules import dqn_targets
from lab.approximators.network import Adam, Network, huber_grad
from lab.common.settings import Settings


class NetworkSettings(Settings):
    """The neural Q-learners: NFQ (lab/algorithms/nfq.py) and DQN."""

    section = "network"

    hidden: list[Annotated[int, Field(ge=1, le=256)]] = Field([64, 64], min_length=1, max_length=4,
                                                              description="units of each hidden layer")
    lr: float = Field(1e-3, gt=0, le=1, description="Adam's step size α")
    batch: int = Field(64, ge=1, le=4096, description="transitions per mini-batch")
    memory: int = Field(50_000, ge=100, le=1_000_000, description="replay memory, transitions (DQN)")
    learning_starts: int = Field(1000, ge=0, le=1_000_000, description="steps of acting before the first update "
                                 "(DQN)")
    target_every: int = Field(500, ge=1, le=1_000_000, description="steps between copies of the target network "
                              "(DQN)")
    epsilon_steps: int = Field(10_000, ge=1, le=10_000_000, description="ε falls linearly from online.epsilon to "
                               "online.epsilon_min over these steps (DQN)")
    epochs: int = Field(5, ge=1, le=1000, description="passes over every transition so far in each refit (NFQ)")
    hints: int = Field(1000, ge=0, le=100_000, description="hint-to-goal patterns in X⁺ with the target 0 (NFQ)")



@dataclass(frozen=True)
class BalanceTask:
    """Gymnasium's CartPole task: reward 1 per step while |x| ≤ 2.4 m and |θ| ≤ 12°, the episode ends outside."""

    limits: tuple[float, float] = (2.4, 12 * np.pi / 180)
    axes: tuple[int, int] = (0, 1)
    start: float = 0.05  # every state uniform in ±start

    def failed(self, x: np.ndarray) -> np.ndarray:
        return (np.abs(x[:, list(self.axes)]) > self.limits).any(axis=1)


@dataclass(frozen=True)
class DQNSettings:
    actions: tuple[float, ...] = (-10.0, 10.0)  # N
    episodes: int = 300
    max_steps: int = 500
    gamma: float = 0.99
    lr: float = 1e-3
    batch: int = 64
    memory: int = 50_000
    learning_starts: int = 1000  # steps of acting before the first update
    train_every: int = 1  # steps between Adam steps
    target_every: int = 500  # steps between copies w⁻ ← w
    epsilon: float = 1.0
    epsilon_final: float = 0.05
    epsilon_steps: int = 10_000  # ε falls linearly to its final value over these steps
    hidden: tuple[int, ...] = (64, 64)  # ReLU units
    check_every: int = 10  # episodes between trials of the greedy network (no exploration) from fixed starts
    check_starts: int = 10


class QValues:
    """Q(x, ·) of a state network: inputs scaled by the plant's box, one output per action."""

    def __init__(self, net: Network, scale: np.ndarray, actions: np.ndarray):
        self.net, self.scale, self.actions = net, scale, np.asarray(actions, float)

    def values(self, x: np.ndarray) -> np.ndarray:
        return self.net(x / self.scale)

    def greedy(self, x: np.ndarray) -> np.ndarray:
        return self.values(x).argmax(axis=1)


def q_values(plant, settings: DQNSettings, rng: np.random.Generator) -> QValues:
    scale = np.maximum(np.abs(plant.x_low), np.abs(plant.x_high))
    net = Network((len(scale), *settings.hidden, len(settings.actions)), rng, hidden="relu", output="linear")
    return QValues(net, scale, np.array(settings.actions))


def epsilon_at(settings: DQNSettings, step: int) -> float:
    frac = min(1.0, step / settings.epsilon_steps)
    return settings.epsilon + frac * (settings.epsilon_final - settings.epsilon)


def trial(plant, task: BalanceTask, q: QValues, starts: np.ndarray, steps: int) -> np.ndarray:
    """Steps the greedy network keeps each start inside the task's limits (all at once, up to `steps`)."""
    x, alive, count = starts.copy(), np.ones(len(starts), bool), np.zeros(len(starts), int)
    for _ in range(steps):
        x = plant.step(x, q.actions[q.greedy(x)][:, None])
        alive &= ~task.failed(x)
        count += alive
    return count


def run(plant, task: BalanceTask, settings: DQNSettings, rng: np.random.Generator) -> Iterator[Iterate]:
    """One Iterate per episode: θ = the online network's weights at its end, the episode's states as trajectory.
    Every `check_every` episodes the greedy network is tried from fixed starts of the episodes' distribution
    (`trial`): its diagnostics then say how many it balanced for max_steps (`greedy_balanced`) and the mean
    steps (`greedy_steps`); the consumer may stop there ("solved")."""
    q = q_values(plant, settings, rng)
    target = q.net.copy()
    adam = Adam(q.net, settings.lr)
    n, cap = len(plant.x_low), settings.memory
    X, A, R, Xn, E = np.empty((cap, n)), np.empty(cap, np.int64), np.empty(cap), np.empty((cap, n)), np.empty(cap)
    size = head = step = 0
    rows = np.arange(settings.batch)
    check_starts = np.random.default_rng(12345).uniform(-task.start, task.start, (settings.check_starts, n))
    for k in range(settings.episodes):
        x = rng.uniform(-task.start, task.start, (1, n))
        states, ret, losses, w_before = [x[0]], 0.0, [], q.net.w.copy()
        for _ in range(settings.max_steps):
            eps = epsilon_at(settings, step)
            a = int(rng.integers(len(q.actions))) if rng.random() < eps else int(q.greedy(x)[0])
            x_next = plant.step(x, q.actions[a : a + 1][None])
            ended = bool(task.failed(x_next)[0])
            r = 0.0 if ended else 1.0
            X[head], A[head], R[head], Xn[head], E[head] = x[0], a, r, x_next[0], ended
            head, size, step = (head + 1) % cap, min(size + 1, cap), step + 1
            ret += r
            states.append(x_next[0])
            x = x_next
            if size >= settings.learning_starts and step % settings.train_every == 0:
                b = rng.integers(size, size=settings.batch)
                y = dqn_targets(R[b], settings.gamma, E[b], target(Xn[b] / q.scale))
                pred, acts = q.net.forward(X[b] / q.scale)
                loss, d_chosen = huber_grad(pred[rows, A[b]], y)
                d_out = np.zeros_like(pred)
                d_out[rows, A[b]] = d_chosen
                adam.step(q.net.gradient(acts, d_out))
                losses.append(loss)
            if step % settings.target_every == 0:
                target.load(q.net)
            if ended:
                break
        diagnostics = {"episode_return": ret, "length": len(states) - 1, "epsilon": eps,
                       "loss": float(np.mean(losses)) if losses else 0.0, "steps": step}
        if (k + 1) % settings.check_every == 0:
            balanced = trial(plant, task, q, check_starts, settings.max_steps)
            diagnostics["greedy_balanced"] = int((balanced >= settings.max_steps).sum())
            diagnostics["greedy_steps"] = float(balanced.mean())
        yield Iterate(k=k + 1, delta=float(np.abs(q.net.w - w_before).max()), theta=q.net.w.copy(),
                      diagnostics=diagnostics, trajectory=np.array(states))
