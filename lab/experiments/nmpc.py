"""Nonlinear MPC swings the DC-motor pendulum up within ±3 V (the course's MPC part, on a nonlinear plant).

The run's iterates are the closed loop's control periods (lab/algorithms/nmpc.py: `receding_horizon`), so that
the page's pause and step move one NMPC solve. The stage cost is the swing-up lessons' reward, 5α² + 0.1α̇² + u²
(α wrapped, 0 = up), times T_c; the model is the plant's own ODE (`Pendulum.angular_acceleration`, in CasADi's
symbols), integrated by RK4 over each control period; the closed loop runs on the numpy plant. summary.json's
`mpc` block says what the learner looks at: whether and when the pendulum got up, the solver's verdicts,
iterations and time per solve, the largest input and the realized cost.
"""

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from lab.algorithms import nmpc
from lab.algorithms.errors import MissingExtra
from lab.algorithms.iterate import Iterate
from lab.experiments.base import Experiment
from lab.experiments.lqr import LQR_LAYOUT

UP_BOX = (0.3, 3.0)  # "up": |α| ≤ 0.3 rad and |α̇| ≤ 3 rad/s (the swing-up lessons' goal region)


@dataclass(eq=False)
class NMPCExperiment(Experiment):
    layout = LQR_LAYOUT
    terminal_weight: np.ndarray | None = field(default=None, init=False)  # the run's NMPC's P, once it is built

    @property
    def hold(self) -> int:
        """Plant steps per control period."""
        return int(round(self.config.nmpc.period / self.system.dt))

    @cached_property
    def weights(self) -> tuple[np.ndarray, np.ndarray]:
        return np.diag(self.config.reward.q), self.config.reward.r * np.eye(1)

    def controller(self, it: Iterate | None = None) -> nmpc.NMPC:
        """A fresh NMPC of the config (its own CasADi problem and warm start)."""
        try:
            import casadi as ca
        except ImportError:
            raise MissingExtra("nonlinear MPC needs CasADi, an optional extra of the lab: "
                               "pip install -e '.[nmpc]'") from None

        c, p, (Q, R) = self.config.nmpc, self.system, self.weights
        return nmpc.NMPC(lambda x, u: ca.vertcat(x[1], p.angular_acceleration(x[0], x[1], u, sin=ca.sin)),
                         2, 1, c.horizon, self.hold * p.dt, Q, R, p.u_low, p.u_high,
                         x_low=np.array([-np.inf, -p.max_speed]), x_high=np.array([np.inf, p.max_speed]),
                         angles=(0,), terminal=c.terminal)

    def periods(self) -> int:
        return int(round(self.config.nmpc.duration_s / self.config.nmpc.period))

    def receding_horizon(self):
        """The closed loop's periods; the problem is built at the first (a missing CasADi is the run's error)."""
        controller = self.controller()
        self.terminal_weight = controller.P
        yield from nmpc.receding_horizon(controller, self.system.step, self.config.evaluation.initial_state,
                                         self.periods(), self.hold)

    def done(self, it: Iterate) -> bool:
        return it.k >= min(self.periods(), self.config.algorithm.max_iter)

    def natural_end(self) -> tuple[int, str]:
        return self.periods(), "control periods of the closed loop"

    def figures(self, its: list[Iterate]) -> dict:
        """What summary.json's `mpc` block says of the closed loop (one entry per control period)."""
        d = [it.diagnostics for it in its]
        x = np.array([[e["x0"], e["x1"]] for e in d])
        u = np.array([e["u0"] for e in d])
        up = (np.abs(x[:, 0]) <= UP_BOX[0]) & (np.abs(x[:, 1]) <= UP_BOX[1])
        stays = np.flatnonzero(~up)
        Q, R = self.weights
        period = self.config.nmpc.period
        return {"constraint_violations": int((np.abs(u) > self.system.u_high[0] + 1e-6).sum()),
                "infeasible_steps": int(sum(not e["success"] for e in d)), "max_abs_u": float(np.abs(u).max()),
                "cost": float(period * (np.einsum("ki,ij,kj->", x, Q, x) + R[0, 0] * (u**2).sum())),
                "time_up_s": None if not up.any() else float(period * np.argmax(up)),
                "stays_up_from_s": None if not up[-1] else float(period * (stays[-1] + 1 if len(stays) else 0)),
                "ipopt_iterations_median": float(np.median([e["ipopt_iterations"] for e in d])),
                "solve_ms_median": float(np.median([e["solve_ms"] for e in d])),
                "solve_ms_max": float(max(e["solve_ms"] for e in d)), "final_state": [float(v) for v in x[-1]]}

    @cached_property
    def loop(self) -> list[Iterate]:
        """The run's control periods so far (record_iterate sees each)."""
        return []

    def record_iterate(self, rec, it: Iterate) -> None:
        self.loop.append(Iterate(k=it.k, delta=it.delta, diagnostics=it.diagnostics))
        d = it.diagnostics
        rec.document("mpc/step", it.k, f"period {it.k}: u = {d['u0']:.4g} V, IPOPT "
                                           f"{'solved' if d['success'] else 'FAILED'} in {d['ipopt_iterations']} "
                                           "iterations")

    def record_final(self, rec, it: Iterate, rollout=None) -> dict:
        c = self.config.nmpc
        return {"mpc": {**self.figures(self.loop), "horizon": c.horizon, "period_s": c.period,
                        "terminal": c.terminal}}

    def params(self, it: Iterate | None) -> dict[str, np.ndarray]:
        return {} if self.terminal_weight is None else {"P": self.terminal_weight}
