"""Neural fitted Q-iteration (NFQ): a Q-network refitted on every transition seen so far, after every episode.

Costs, not rewards: Q(x, u) ≥ 0 is the discounted cost-to-go, the policy is greedy in it, h(x) = argmin_u Q(x, u).
After episode k (ε-greedy in Q_k) the batch D holds every transition (x, u, c, x′) so far, and

    target(x, u) = 1                               if x′ fails (the episode ends there),
                   c(x′) + γ min_b Q_k(x′, b)      otherwise,

with c = 0 in the goal set X⁺, c_step elsewhere, plus Riedmiller's hint-to-goal patterns (states in X⁺ with the
target 0). Q_{k+1} is the network fitted to these targets over all of D, warm-started from Q_k: `epochs` passes
of Adam in mini-batches (the default), or `epochs` full-batch Rprop steps (Riedmiller's trainer; with the
source's settings it learned in fewer of the seeds tried, see the lesson). The network takes (x, u), scaled, and
ends in a sigmoid, so that Q ∈ (0, 1); it computes in float32 (a refit's ~10⁵ rows cost half as much).
Every `check_every` episodes the greedy network is tried from fixed starts; the last iterate carries the best
of those networks (`run`). Source: M. Riedmiller, "Neural fitted Q iteration – first experiences with a data
efficient neural reinforcement learning method", ECML 2005; the course's wheeled-pendulum study (its settings
are the defaults of `NFQSettings`).
"""

from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from lab.algorithms.iterate import Iterate
from lab.algorithms.update_rules import nfq_targets
from lab.approximators.network import Adam, Network, Rprop, fit, fit_minibatches


@dataclass(frozen=True)
class CostTask:
    """The source's sparse cost on (x, θ): 0 inside X⁺, 1 (and the end) outside the allowed box, c_step between."""

    goal: tuple[float, float] = (0.05, 0.03)  # X⁺ = {|x| ≤ 0.05 m, |θ| ≤ 0.03 rad}
    allowed: tuple[float, float] = (1.0, np.pi / 2)  # fails outside {|x| ≤ 1 m, |θ| ≤ π/2}
    c_step: float = 0.01
    axes: tuple[int, int] = (0, 1)

    def classify(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(in X⁺, failed) for rows of states."""
        z = np.abs(x[:, list(self.axes)])
        return (z <= self.goal).all(axis=1), (z > self.allowed).any(axis=1)

    def cost(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The cost of arriving in x′ (rows) and whether it fails."""
        goal, failed = self.classify(x)
        return np.where(failed, 1.0, np.where(goal, 0.0, self.c_step)), failed


@dataclass(frozen=True)
class NFQSettings:
    actions: tuple[float, ...] = (-2.5, -1.0, -0.1, 0.1, 1.0, 2.5)  # N m
    episodes: int = 200
    episode_steps: int = 600  # 6 s of 10 ms
    gamma: float = 0.99
    epsilon: float = 0.1
    epsilon_decay: float = 0.98  # per episode
    start_low: tuple[float, ...] = (-0.5, -0.3, 0.0, 0.0)
    start_high: tuple[float, ...] = (0.5, 0.3, 0.0, 0.0)
    hidden: tuple[int, ...] = (20, 20)  # tanh units
    epochs: int = 5  # passes over the batch (Adam) or full-batch steps (Rprop) per refit
    iterations: int = 1  # Q-iterations per episode: targets recomputed, then `epochs` Rprop steps, this many times
    hints: int = 1000  # hint-to-goal patterns: states in X⁺ (at rest, ± hint_speed) with the target 0
    hint_speed: float = 0.1
    trainer: str = "adam"  # "adam": `epochs` passes in mini-batches; "rprop": `epochs` full-batch Rprop steps
    batch: int = 256  # Adam's mini-batch
    lr: float = 1e-3  # Adam's step size
    step0: float = 0.01  # Rprop's first step size
    step_max: float = 50.0  # and its largest
    check_every: int = 10  # episodes between trials of the greedy network from `check_starts` starts
    check_starts: int = 10


class QNetwork:
    """Q(x, u) as one network of the scaled (x, u): `values(x)` (N, actions) and the greedy index."""

    def __init__(self, net: Network, scale: np.ndarray, actions: np.ndarray):
        self.net, self.scale, self.actions = net, scale, np.asarray(actions, float)

    def inputs(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        return np.column_stack([x, u]) / self.scale

    def values(self, x: np.ndarray) -> np.ndarray:
        """Q(x, u_j) for rows x and every action j."""
        n, m = len(x), len(self.actions)
        z = self.inputs(np.repeat(x, m, axis=0), np.tile(self.actions, n))
        return self.net(z).reshape(n, m)

    def greedy(self, x: np.ndarray) -> np.ndarray:
        return self.values(x).argmin(axis=1)


def q_network(plant, settings: NFQSettings, rng: np.random.Generator) -> QNetwork:
    scale = np.append(np.maximum(np.abs(plant.x_low), np.abs(plant.x_high)), max(np.abs(settings.actions)))
    net = Network((len(scale), *settings.hidden, 1), rng, hidden="tanh", output="sigmoid", dtype=np.float32)
    return QNetwork(net, scale, np.array(settings.actions))


def targets(q: QNetwork, c: np.ndarray, failed: np.ndarray, x_next: np.ndarray, gamma: float) -> np.ndarray:
    """1 where x′ failed, else c + γ min_b Q(x′, b)."""
    return nfq_targets(c, gamma, failed, q.values(x_next))


def hint_to_goal(task: CostTask, settings: NFQSettings, actions: np.ndarray, n: int, rng: np.random.Generator):
    """Riedmiller's hint-to-goal heuristic: artificial patterns (x, u) with x in X⁺ and any action, whose target is
    0. Without them the cost says nothing until an exploring episode happens to pass through X⁺: with
    c_step = 1 − γ, falling after any number of steps costs exactly 1, as does never arriving."""
    x = rng.uniform(-settings.hint_speed, settings.hint_speed, (settings.hints, n))
    x[:, list(task.axes)] = rng.uniform(-1, 1, (settings.hints, 2)) * task.goal
    return x, rng.choice(actions, settings.hints)


def trial(plant, task: CostTask, q: QNetwork, starts: np.ndarray, steps: int, settle: int = 100) -> tuple[int, float]:
    """The greedy network from each start for `steps` steps (all at once): how many never fail and spend the last
    `settle` steps in X⁺, and their total cost (the episodes' own)."""
    x, alive, settled, cost = starts.copy(), np.ones(len(starts), bool), np.ones(len(starts), bool), 0.0
    for k in range(steps):
        x = plant.step(x, q.actions[q.greedy(x)][:, None])
        c, failed = task.cost(x)
        cost += float(c[alive].sum())  # a fall costs 1, once
        alive &= ~failed
        if k >= steps - settle:
            settled &= task.classify(x)[0]
    return int((alive & settled).sum()), cost


def run(plant, task: CostTask, settings: NFQSettings, rng: np.random.Generator) -> Iterator[Iterate]:
    """One Iterate per episode: θ = the network's weights after the refit, the episode's states as trajectory.

    Every `check_every` episodes the greedy network is tried from fixed starts in the episodes' box (`trial`);
    the last episode's iterate carries the best network of those trials (most starts brought into X⁺ and kept
    there, then the lowest cost), not necessarily the last refit's: a refit can undo what earlier ones had
    learned. Its diagnostics say which episode's network it is (`selected`)."""
    q = q_network(plant, settings, rng)
    trainer = (Adam(q.net, settings.lr) if settings.trainer == "adam"  # either one's state carries over refits
               else Rprop(q.net, step0=settings.step0, step_max=settings.step_max))
    n = len(plant.x_low)
    cap = settings.episodes * settings.episode_steps
    X, U, C, Xn, F = np.empty((cap, n)), np.empty(cap), np.empty(cap), np.empty((cap, n)), np.empty(cap, bool)
    size = 0
    low, high = np.array(settings.start_low), np.array(settings.start_high)
    check_starts = np.random.default_rng(12345).uniform(low, high, (settings.check_starts, n))
    best = (-1, np.inf, 0, q.net.w.copy())  # stabilized, cost, episode, weights
    for k in range(settings.episodes):
        eps = settings.epsilon * settings.epsilon_decay**k
        x = rng.uniform(low, high)[None]
        states, cost = [x[0]], 0.0
        for _ in range(settings.episode_steps):
            j = int(rng.integers(len(q.actions))) if rng.random() < eps else int(q.greedy(x)[0])
            x_next = plant.step(x, q.actions[j : j + 1][None])
            c, failed = task.cost(x_next)
            X[size], U[size], C[size], Xn[size], F[size] = x[0], q.actions[j], c[0], x_next[0], failed[0]
            size += 1
            cost += float(c[0])
            states.append(x_next[0])
            x = x_next
            if failed[0]:
                break
        w_before = q.net.w.copy()
        xh, uh = hint_to_goal(task, settings, q.actions, n, rng)
        z = q.inputs(np.concatenate([X[:size], xh]), np.concatenate([U[:size], uh]))
        for _ in range(settings.iterations):
            y = np.concatenate([targets(q, C[:size], F[:size], Xn[:size], settings.gamma), np.zeros(len(uh))])
            if settings.trainer == "adam":
                losses = fit_minibatches(q.net, trainer, z, y[:, None], settings.epochs, settings.batch, rng)
            else:
                losses = fit(q.net, trainer, z, y[:, None], settings.epochs)
        diagnostics = {"episode_cost": cost, "length": len(states) - 1, "failed": bool(failed[0]), "epsilon": eps,
                       "loss": losses[-1], "transitions": size}
        theta = q.net.w.copy()
        if (k + 1) % settings.check_every == 0 or k + 1 == settings.episodes:
            stabilized, trial_cost = trial(plant, task, q, check_starts, settings.episode_steps)
            diagnostics["trial_stabilized"] = stabilized
            if (stabilized, -trial_cost) > (best[0], -best[1]):
                best = (stabilized, trial_cost, k + 1, theta)
        if k + 1 == settings.episodes:
            theta = best[3]
            diagnostics["selected"] = best[2]
        yield Iterate(k=k + 1, delta=float(np.abs(q.net.w - w_before).max()), theta=theta, diagnostics=diagnostics,
                      trajectory=np.array(states))
