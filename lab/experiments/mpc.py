"""MPC against clipped LQR on a linear plant with box constraints (the course's MPC part).

The run's iterates are the closed loop's steps (lab/algorithms/mpc.py: `receding_horizon`), so that the page's
pause and step move one MPC step. Beside it, the same start under the LQR gain clipped to the input bound,
u = clip(−Kx), which knows nothing of the state bound. summary.json's `mpc` block counts what the learner is
asked to look at: constraint violations, infeasible steps, the largest input and the realized cost
Σ xᵀQx + uᵀRu, for each controller.
"""

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from lab.algorithms import lqr, mpc
from lab.algorithms.iterate import Iterate
from lab.experiments.base import Experiment
from lab.experiments.lqr import LQR_LAYOUT

MAP_SHAPE = (41, 41)


@dataclass(eq=False)
class MPCExperiment(Experiment):
    layout = LQR_LAYOUT

    @cached_property
    def weights(self) -> tuple[np.ndarray, np.ndarray]:
        m = len(self.system.input_names)
        return np.diag(self.config.reward.q), self.config.reward.r * np.eye(m)

    @cached_property
    def lqr_solution(self) -> tuple[np.ndarray, np.ndarray]:
        """K and P of the (undiscounted) DARE."""
        A, B = self.system.linearize()
        K, P, _ = lqr.dlqr(A, B, *self.weights)
        return K, P

    @property
    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(u_max, x_max) as vectors."""
        c = self.config.mpc
        return np.full(len(self.system.input_names), c.u_max), np.full(len(self.system.state_names), c.x_max)

    def controller(self, it: Iterate | None = None) -> mpc.MPC:
        """A fresh MPC of the config (its own OSQP solver and warm start)."""
        c, (A, B), (Q, R) = self.config.mpc, self.system.linearize(), self.weights
        K, P = self.lqr_solution
        u, x = self.bounds
        return mpc.MPC(A, B, Q, R, c.horizon, -u, u, P=None if c.terminal == "none" else P, x_low=-x, x_high=x,
                       terminal_box=np.full(len(x), c.terminal_box) if c.terminal == "set" else None,
                       K=K, N_c=c.lqr_after or None)

    def step(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """The plant without its own input clipping (MPC keeps |u| ≤ u_max itself; clipped LQR clips)."""
        A, B = self.system.linearize()
        return x @ A.T + u @ B.T

    def receding_horizon(self):
        e = self.config.evaluation
        return mpc.receding_horizon(self.controller(), self.step, np.asarray(e.initial_state, float),
                                    self.config.mpc.steps)

    def done(self, it: Iterate) -> bool:
        return it.k >= min(self.config.mpc.steps, self.config.algorithm.max_iter) or it.delta <= self.config.algorithm.tol

    def natural_end(self) -> tuple[int, str]:
        return self.config.mpc.steps, "steps of the closed loop (mpc.steps)"

    def clipped_lqr(self, x0, steps: int | None = None) -> tuple[np.ndarray, np.ndarray]:
        """The states and inputs of u = clip(−Kx) from x₀."""
        K, _ = self.lqr_solution
        u_max, _ = self.bounds
        x, us = [np.asarray(x0, float)], []
        for _ in range(steps or self.config.mpc.steps):
            us.append(np.clip(-K @ x[-1], -u_max, u_max))
            x.append(self.step(x[-1][None], us[-1][None])[0])
        return np.array(x), np.array(us)

    def figures(self, x: np.ndarray, u: np.ndarray, infeasible: int) -> dict:
        """What summary.json's `mpc` block says of one controller's closed loop."""
        u_max, x_max = self.bounds
        return mpc.loop_figures(x, u, *self.weights, -x_max, x_max, -u_max, u_max, infeasible)

    def policy_map(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """MPC's first input u₀*(x) over the state box (NaN where its QP is infeasible: explicit MPC's regions, in
        pictures), and clipped LQR's, on MAP_SHAPE points."""
        _, x_max = self.bounds
        g0, g1 = (np.linspace(-x_max[i], x_max[i], MAP_SHAPE[i]) for i in range(2))
        points = np.stack(np.meshgrid(g0, g1, indexing="ij"), axis=-1).reshape(-1, 2)
        controller, K = self.controller(), self.lqr_solution[0]
        u_max, _ = self.bounds
        u_mpc = np.array([s.u[0] if (s := controller.solve(p)).feasible else np.nan for p in points])
        u_lqr = np.clip(-(points @ K.T)[:, 0], -u_max[0], u_max[0])
        return points, u_mpc.reshape(MAP_SHAPE), u_lqr.reshape(MAP_SHAPE)

    def record_iterate(self, rec, it: Iterate) -> None:
        rec.document("mpc/step", it.k, f"step {it.k}: u = {it.diagnostics['u0']:.4g}, "
                                           f"{'feasible' if it.diagnostics['feasible'] else 'INFEASIBLE'}, "
                                           f"{it.diagnostics['osqp_iterations']} OSQP iterations")

    def record_final(self, rec, it: Iterate, rollout=None) -> dict:
        x0 = np.asarray(self.config.evaluation.initial_state, float)
        loop = mpc.closed_loop(self.controller(), self.step, x0, self.config.mpc.steps)
        x_lqr, u_lqr = self.clipped_lqr(x0)
        mpc_row = self.figures(loop.x, loop.u, int((~loop.feasible).sum()))
        return {"mpc": {**mpc_row, "horizon": self.config.mpc.horizon, "terminal": self.config.mpc.terminal,
                        "osqp_iterations": int(loop.iterations.sum()),
                        "comparison": [{"controller": "MPC", **mpc_row},
                                       {"controller": "clipped LQR", **self.figures(x_lqr, u_lqr, 0)}]}}

    def params(self, it: Iterate | None) -> dict[str, np.ndarray]:
        K, P = self.lqr_solution
        return {"K": K, "P": P}
