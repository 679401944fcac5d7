"""Nonlinear MPC: multiple shooting in CasADi, solved by IPOPT at every control period, warm-started.

At the measured state x̂, over N control periods of T_c (the input held over each),

    min   Σ_{k<N} T_c (x̃_kᵀ Q x̃_k + u_kᵀ R u_k) + x̃_Nᵀ P x̃_N
    s.t.  x_{k+1} = F(x_k, u_k)   (RK4 of the plant's ODE over T_c, `substeps` steps),   x_0 = x̂,
          u_low ≤ u_k ≤ u_high,   x_low ≤ x_k ≤ x_high,

where x̃ is x with its angles wrapped to (−π, π] (atan2(sin, cos)), so that every turn of the pendulum costs the
same. Multiple shooting keeps x_k as variables with the dynamics as equality constraints: IPOPT may start from an
infeasible guess (the last plan shifted by one period) and the problem stays well conditioned over long
horizons. P: none, or the DARE's solution for the model linearized at the target and discretized as F is, with
the weights T_c Q and T_c R ("lqr"), so that near the target with no bound active u_0* is that LQR's −Kx̂.
CasADi rather than do-mpc: do-mpc builds on the same CasADi and IPOPT (its default discretization is orthogonal
collocation) and adds a model/simulator/estimator framework the lab has already; a thin layer over CasADi keeps
the formula in view. Source: the course's MPC part; J. B. Rawlings, D. Q. Mayne, M. M. Diehl, Model Predictive
Control, 2017, ch. 8 (numerical optimal control, multiple shooting); J. A. E. Andersson et al., "CasADi",
Math. Prog. Comp. 11, 2019.
"""

import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from pydantic import Field

from lab.algorithms import lqr
from lab.algorithms.iterate import Iterate
from lab.algorithms.mpc import Solution
from lab.common.settings import Settings


class NMPCSettings(Settings):
    """Nonlinear MPC: CasADi's multiple shooting, IPOPT at every control period."""

    section = "nmpc"

    horizon: int = Field(10, ge=1, le=100, description="prediction horizon N, control periods")
    period: float = Field(0.05, ge=0.005, le=0.5, description="control period T_c (the input held), s; a multiple "
                          "of the plant's sampling time")
    terminal: Literal["none", "lqr"] = Field("lqr", description="terminal cost: none, or the LQR's x_NᵀPx_N (the "
                                              "DARE of the discretized model at the top)")
    duration_s: float = Field(4.0, gt=0, le=30, description="closed-loop time simulated, s")



@dataclass(eq=False)
class NMPC:
    ode: Callable  # (x, u) → ẋ, for CasADi symbols (a column x, a scalar or column u)
    n: int
    m: int
    N: int
    period: float  # T_c, s
    Q: np.ndarray
    R: np.ndarray
    u_low: np.ndarray
    u_high: np.ndarray
    x_low: np.ndarray | None = None
    x_high: np.ndarray | None = None
    angles: tuple[int, ...] = ()  # states wrapped in the cost (and in the warm start)
    terminal: str = "lqr"  # "none" or "lqr"
    target: np.ndarray | None = None  # the equilibrium the cost is measured from (default 0)
    substeps: int = 5
    max_iter: int = 200
    plan: tuple[np.ndarray, np.ndarray] | None = field(default=None, init=False)

    def __post_init__(self):
        import casadi as ca  # an optional extra (pip install -e ".[nmpc]"): only this lesson loads it

        self.ca = ca
        n, m, N = self.n, self.m, self.N
        self.target_x = np.zeros(n) if self.target is None else np.asarray(self.target, float)
        x, u = ca.SX.sym("x", n), ca.SX.sym("u", m)
        self.F = ca.Function("F", [x, u], [self.rk4(x, u)])
        opti = ca.Opti()
        X, U, x0 = opti.variable(n, N + 1), opti.variable(m, N), opti.parameter(n)
        cost = 0
        for k in range(N):
            d = self.deviation(X[:, k])
            cost += self.period * (ca.mtimes([d.T, self.Q, d]) + ca.mtimes([U[:, k].T, self.R, U[:, k]]))
            opti.subject_to(X[:, k + 1] == self.F(X[:, k], U[:, k]))
        self.P = self.terminal_weight() if self.terminal == "lqr" else None
        if self.P is not None:
            d = self.deviation(X[:, N])
            cost += ca.mtimes([d.T, self.P, d])
        opti.minimize(cost)
        opti.subject_to(X[:, 0] == x0)
        opti.subject_to(opti.bounded(np.asarray(self.u_low, float), U, np.asarray(self.u_high, float)))
        if self.x_low is not None:
            for i in range(n):
                opti.subject_to(opti.bounded(float(self.x_low[i]), X[i, 1:], float(self.x_high[i])))
        opti.solver("ipopt", {"print_time": False}, {"print_level": 0, "sb": "yes", "max_iter": self.max_iter})
        self.opti, self.X, self.U, self.x0 = opti, X, U, x0

    def rk4(self, x, u):
        h = self.period / self.substeps
        for _ in range(self.substeps):
            k1 = self.ode(x, u)
            k2 = self.ode(x + h / 2 * k1, u)
            k3 = self.ode(x + h / 2 * k2, u)
            k4 = self.ode(x + h * k3, u)
            x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        return x

    def deviation(self, x):
        """x − target with the angle states wrapped to (−π, π]."""
        ca = self.ca
        parts = [ca.atan2(ca.sin(x[i] - self.target_x[i]), ca.cos(x[i] - self.target_x[i])) if i in self.angles
                 else x[i] - self.target_x[i] for i in range(self.n)]
        return ca.vertcat(*parts)

    def linearization(self) -> tuple[np.ndarray, np.ndarray]:
        """(A_d, B_d) = Jacobians of F at the target with u = 0: the model the terminal LQR is designed for."""
        ca = self.ca
        x, u = ca.SX.sym("x", self.n), ca.SX.sym("u", self.m)
        jacobians = ca.Function("linearized", [x, u], [ca.jacobian(self.F(x, u), x), ca.jacobian(self.F(x, u), u)])
        A, B = jacobians(self.target_x, np.zeros(self.m))
        return np.array(A), np.array(B)

    def terminal_weight(self) -> np.ndarray:
        """P of the DARE for (A_d, B_d) with the weights T_c Q and T_c R (the stage cost's)."""
        A, B = self.linearization()
        return lqr.dlqr(A, B, self.period * self.Q, self.period * self.R)[1]

    def solve(self, x0) -> Solution:
        """u_0* from x̂ = x0, the plan, IPOPT's verdict, iterations and wall time."""
        x0 = np.asarray(x0, float)
        opti = self.opti
        opti.set_value(self.x0, x0)
        if self.plan is None:
            opti.set_initial(self.X, np.tile(x0[:, None], (1, self.N + 1)))
            opti.set_initial(self.U, np.zeros((self.m, self.N)))
        else:
            X, U = self.plan
            X = np.hstack([X[:, 1:], X[:, -1:]])
            for i in self.angles:  # the measured angle is wrapped: the guess turns by the same whole turns
                X[i] += 2 * np.pi * np.round((x0[i] - X[i, 0]) / (2 * np.pi))
            opti.set_initial(self.X, X)
            opti.set_initial(self.U, np.hstack([U[:, 1:], U[:, -1:]]))
        start = time.perf_counter()
        try:
            sol, success = opti.solve(), True
        except RuntimeError:  # IPOPT gave up (iterations, infeasibility): its last iterate is still a plan
            sol, success = opti.debug, False
        seconds = time.perf_counter() - start
        X = np.asarray(sol.value(self.X), float).reshape(self.n, self.N + 1)
        U = np.asarray(sol.value(self.U), float).reshape(self.m, self.N)
        self.plan = (X, U)
        stats = opti.stats()
        return Solution(np.clip(U[:, 0], self.u_low, self.u_high), X.T, U.T, success, str(stats["return_status"]),
                        int(stats["iter_count"]), seconds)


def receding_horizon(nmpc: NMPC, step: Callable[[np.ndarray, np.ndarray], np.ndarray], x0, periods: int,
                     hold: int) -> Iterator[Iterate]:
    """The closed loop one control period at a time: solve from x_k, hold u_0* over `hold` plant steps. Iterate k
    holds x_k, u_0*, IPOPT's verdict, iterations and time, and the plan's states as its trajectory;
    delta = ‖x_{k+1} − target‖∞ (angles wrapped)."""
    x = np.asarray(x0, float)
    target = nmpc.target_x
    for k in range(periods):
        sol = nmpc.solve(x)
        u, x_next = sol.u, x
        for _ in range(hold):
            x_next = step(x_next[None], u[None])[0]
        d = x_next - target
        for i in nmpc.angles:
            d[i] = (d[i] + np.pi) % (2 * np.pi) - np.pi
        yield Iterate(k=k + 1, delta=float(np.abs(d).max()),
                      diagnostics={"success": sol.feasible, "ipopt_iterations": sol.iterations,
                                   "solve_ms": 1e3 * sol.seconds,
                                   **{f"x{i}": float(v) for i, v in enumerate(x)},
                                   **{f"u{i}": float(v) for i, v in enumerate(u)}},
                      trajectory=sol.x_pred)
        x = x_next
