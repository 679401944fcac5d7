"""The neural Q-learners' experiment: DQN on the cart-pole, NFQ on the wheeled pendulum (one iterate per episode).

An iterate's θ is the Q-network's flat weight vector; the page draws its greedy map and max_u Q on a 2-D slice as
for the linear Q-functions (NFQ's Q is a cost, drawn as −Q so that the greedy action is the map's maximum).
The run stops after algorithm.max_iter episodes; DQN's earlier, once its greedy network balances the plant from
every one of the lesson's starts for a whole episode (the algorithm tries it every 10 episodes): the usual
"solved" rule, so that a run ends on a network that works rather than wherever DQN's later oscillations take it.
"""

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from lab.algorithms import dqn, nfq
from lab.algorithms.iterate import Iterate
from lab.experiments.base import Slice, slice_grid
from lab.experiments.q import QExperiment

STARTS = 10  # the lesson's starts: the algorithms' own trial starts (the same fixed draw)
HELD_OUT = 100  # other starts from the same distribution, reported beside the lesson's own


@dataclass(frozen=True)
class GreedyNetwork:
    """x ↦ the action greedy in the network's Q (the `policy` of a Q-function)."""

    model: "nfq.QNetwork | dqn.QValues"

    def policy(self, x: np.ndarray) -> np.ndarray:
        return self.model.actions[self.model.greedy(np.atleast_2d(x))][:, None]


@dataclass(eq=False)
class NetworkExperiment(QExperiment):
    compiled_rollouts = False
    basis = None  # a network has no basis centers to draw

    @property
    def is_nfq(self) -> bool:
        return self.config.algorithm.name != "dqn"  # NFQ, alone or in the wheeled study

    @cached_property
    def system(self):
        from lab.systems import PLANTS

        return PLANTS[self.config.system]()

    @cached_property
    def settings(self):
        cfg, o, net = self.config, self.config.online, self.config.network
        steps = int(round(o.episode_s / self.system.dt))
        if self.is_nfq:
            return nfq.NFQSettings(actions=tuple(cfg.actions), episodes=cfg.algorithm.max_iter, episode_steps=steps,
                                   gamma=cfg.gamma, epsilon=o.epsilon, epsilon_decay=o.epsilon_decay,
                                   hidden=tuple(net.hidden), epochs=net.epochs, hints=net.hints, batch=net.batch,
                                   lr=net.lr)
        return dqn.DQNSettings(actions=tuple(cfg.actions), episodes=cfg.algorithm.max_iter, max_steps=steps,
                               gamma=cfg.gamma, lr=net.lr, batch=net.batch, memory=net.memory,
                               learning_starts=net.learning_starts, target_every=net.target_every,
                               epsilon=o.epsilon, epsilon_final=o.epsilon_min, epsilon_steps=net.epsilon_steps,
                               hidden=tuple(net.hidden))

    @cached_property
    def task(self):
        return nfq.CostTask() if self.is_nfq else dqn.BalanceTask()

    def model(self, theta: np.ndarray):
        """The Q-network with weights θ (NFQ's takes (x, u), DQN's x)."""
        make = nfq.q_network if self.is_nfq else dqn.q_values
        m = make(self.system, self.settings, np.random.default_rng(0))
        m.net.w[:] = theta
        return m

    def q_function(self, theta: np.ndarray) -> GreedyNetwork:  # type: ignore[override]
        return GreedyNetwork(self.model(theta))

    def controllers(self, its: list[Iterate]):
        return super(QExperiment, self).controllers(its)

    def q_at(self, theta: np.ndarray, points: np.ndarray) -> np.ndarray:
        """Q at the states as a reward (NFQ's cost as −Q), (N, actions)."""
        q = self.model(theta).values(points)
        return -q if self.is_nfq else q

    def q_on_plot_grid(self, theta: np.ndarray, cut: Slice | None = None) -> np.ndarray:
        grid, points = slice_grid(self.system, cut or self.default_slice)
        return self.q_at(theta, points).reshape(*grid.shape, -1)

    def draw_starts(self, count: int, seed: int) -> np.ndarray:
        """`count` starts from the episodes' distribution (DQN: every state in ±task.start; NFQ: its start box)."""
        rng = np.random.default_rng(seed)
        n = len(self.system.x_low)
        if self.is_nfq:
            return rng.uniform(self.settings.start_low, self.settings.start_high, (count, n))
        return rng.uniform(-self.task.start, self.task.start, (count, n))

    @cached_property
    def starts(self) -> np.ndarray:
        """The lesson's starts, the ones the stopping rule tries (a fixed draw)."""
        return self.draw_starts(STARTS, 12345)

    def balanced_steps(self, theta: np.ndarray, starts: np.ndarray | None = None) -> np.ndarray:
        """Steps each start stays inside the task's limits under the greedy network (up to one episode): DQN's own
        trial; for NFQ the same count against its allowed box."""
        model, x = self.model(theta), (self.starts if starts is None else starts)
        if not self.is_nfq:
            return dqn.trial(self.system, self.task, model, x, self.settings.max_steps)
        x, alive, steps = x.copy(), np.ones(len(x), bool), np.zeros(len(x), int)
        for _ in range(self.settings.episode_steps):
            x = self.system.step(x, model.actions[model.greedy(x)][:, None])
            alive &= ~self.task.classify(x)[1]
            steps += alive
        return steps

    def done(self, it: Iterate) -> bool:
        """max_iter episodes; DQN also once its greedy network balanced every one of the lesson's starts."""
        if it.k >= self.config.algorithm.max_iter:
            return True
        return not self.is_nfq and it.diagnostics.get("greedy_balanced") == self.settings.check_starts

    def stop_reason(self, it: Iterate, ended: bool = False) -> tuple[str, str]:
        n = self.settings.check_starts
        if it.k < self.config.algorithm.max_iter and it.diagnostics.get("greedy_balanced") == n:
            return "solved", f"at episode {it.k} the greedy network balanced all {n} of the lesson's starts"
        return super().stop_reason(it, ended)

    def record_final(self, rec, it: Iterate, rollout=None) -> dict:
        extra = super().record_final(rec, it, rollout)
        if it is not None:
            steps = self.balanced_steps(it.theta)
            limit = self.settings.episode_steps if self.is_nfq else self.settings.max_steps
            held_out = self.balanced_steps(it.theta, self.draw_starts(HELD_OUT, 54321))
            extra["balance"] = {"starts": len(steps), "steps": [int(s) for s in steps], "of": limit,
                                "balanced": int((steps >= limit).sum()), "episodes": it.k,
                                "held_out_balanced": int((held_out >= limit).sum()), "held_out_starts": HELD_OUT}
        return extra

    def params(self, it: Iterate | None) -> dict[str, np.ndarray]:
        out = {"actions": self.problem.actions}
        if it is not None and it.theta is not None:
            out["theta"] = it.theta
            out["layers"] = np.array(self.model(it.theta).net.sizes)
        return out
