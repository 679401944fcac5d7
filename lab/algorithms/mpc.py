"""Linear model predictive control: a finite-horizon QP, built once (sparse), solved by OSQP at every step.

At the measured state x̂, over the horizon N:

    min   Σ_{k<N} (x_kᵀ Q x_k + u_kᵀ R u_k) + x_Nᵀ P x_N
    s.t.  x_{k+1} = A x_k + B u_k,   x_0 = x̂,
          u_low ≤ u_k ≤ u_high,   x_low ≤ x_k ≤ x_high (k = 1 … N),
          |x_N| ≤ terminal_box (optional terminal set),
          u_k = −K x_k for k ≥ N_c (optional: the "fictitious LQR after N_c steps").

The receding-horizon policy applies u_0* and solves again from the next state. Only x̂ changes between solves,
so the QP's matrices are factorized once and each solve updates two bound vectors and starts from the previous
solution shifted by one step (warm start). With P the solution of the DARE and no constraint active, u_0* is the
LQR input −Kx̂ (the tail beyond N costs exactly x_Nᵀ P x_N). Source: the course's MPC part (J. B. Rawlings,
D. Q. Mayne, M. M. Diehl, Model Predictive Control: Theory, Computation, and Design, 2017, ch. 1-2); the QP layout
follows OSQP's MPC example (B. Stellato et al., "OSQP: an operator splitting solver for quadratic programs",
Math. Prog. Comp. 12, 2020).
"""

from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
import scipy.sparse as sp
from pydantic import Field

from lab.algorithms.iterate import Iterate
from lab.common.settings import Settings


class MPCSettings(Settings):
    """Linear MPC: the horizon, the terminal ingredient and the constraints."""

    section = "mpc"

    horizon: int = Field(10, ge=1, le=100, description="prediction horizon N, steps")
    terminal: Literal["none", "lqr", "set"] = Field(
        "lqr", description="terminal ingredient: none, the LQR cost x_NᵀPx_N, or that cost and the terminal set "
                           "|x_N|∞ ≤ terminal_box")
    terminal_box: float = Field(0.1, gt=0, le=100, description="half-width of the box terminal set")
    lqr_after: int = Field(0, ge=0, le=100, description="N_c: the plan follows u = −Kx after this many free "
                           "steps (0, or the horizon and more: every input free)")
    u_max: float = Field(1.0, gt=0, le=100, description="input bound |u| ≤ this")
    x_max: float = Field(5.0, gt=0, le=1000, description="state bound |x_i| ≤ this")
    steps: int = Field(30, ge=1, le=1000, description="closed-loop steps simulated")


SOLVED = ("solved",)  # OSQP's status strings of a usable solution (not "solved inaccurate", not "infeasible")


@dataclass(frozen=True)
class Solution:
    u: np.ndarray  # u_0*, (m,)
    x_pred: np.ndarray  # (N + 1, n) the predicted states
    u_pred: np.ndarray  # (N, m) the planned inputs
    feasible: bool
    status: str
    iterations: int
    seconds: float = 0.0  # the solver's wall time


@dataclass(eq=False)
class MPC:
    A: np.ndarray
    B: np.ndarray
    Q: np.ndarray
    R: np.ndarray
    N: int
    u_low: np.ndarray
    u_high: np.ndarray
    P: np.ndarray | None = None  # terminal weight (None: no terminal cost)
    x_low: np.ndarray | None = None
    x_high: np.ndarray | None = None
    terminal_box: np.ndarray | None = None  # |x_N| ≤ this (a box terminal set), None: none
    K: np.ndarray | None = None  # with N_c: the fictitious LQR gain u_k = −K x_k for k ≥ N_c
    N_c: int | None = None
    warm: bool = True
    eps: float = 1e-9  # OSQP's absolute and relative tolerances (then polished to the active set's solution)
    last: Solution | None = field(default=None, init=False)

    def __post_init__(self):
        import osqp  # imported when an MPC is built: the other lessons need not load it

        A, B = np.atleast_2d(self.A), np.atleast_2d(self.B)
        n, m, N = A.shape[0], B.shape[1], self.N
        self.n, self.m = n, m
        P = np.zeros((n, n)) if self.P is None else np.asarray(self.P, float)
        # z = (x_0, …, x_N, u_0, …, u_{N−1})
        H = sp.block_diag([sp.kron(sp.eye(N), self.Q), P, sp.kron(sp.eye(N), self.R)], format="csc")
        nx = (N + 1) * n
        dynamics = sp.hstack([sp.kron(sp.eye(N + 1), -sp.eye(n)) + sp.kron(sp.eye(N + 1, k=-1), A),
                              sp.vstack([sp.csc_matrix((n, N * m)), sp.kron(sp.eye(N), B)])])
        rows, low, high = [dynamics], [np.zeros(nx)], [np.zeros(nx)]  # row block 0: x_0 = x̂ (set per solve)
        rows.append(sp.hstack([sp.csc_matrix((N * m, nx)), sp.eye(N * m)]))  # input bounds
        low.append(np.tile(self.u_low, N))
        high.append(np.tile(self.u_high, N))
        if self.x_low is not None:
            rows.append(sp.hstack([sp.csc_matrix((N * n, n)), sp.eye(N * n), sp.csc_matrix((N * n, N * m))]))
            low.append(np.tile(self.x_low, N))
            high.append(np.tile(self.x_high, N))
        if self.terminal_box is not None:
            box = np.asarray(self.terminal_box, float)
            rows.append(sp.hstack([sp.csc_matrix((n, N * n)), sp.eye(n), sp.csc_matrix((n, N * m))]))
            low.append(-box)
            high.append(box)
        if self.N_c is not None and self.N_c < N:
            if self.K is None:
                raise ValueError("N_c: the fictitious LQR after N_c steps needs its gain K")
            tail = N - self.N_c  # u_k + K x_k = 0 for k = N_c … N − 1
            select_x = sp.hstack([sp.csc_matrix((tail, self.N_c)), sp.eye(tail), sp.csc_matrix((tail, 1))])
            select_u = sp.hstack([sp.csc_matrix((tail, self.N_c)), sp.eye(tail)])
            rows.append(sp.hstack([sp.kron(select_x, self.K), sp.kron(select_u, sp.eye(m))]))
            low.append(np.zeros(tail * m))
            high.append(np.zeros(tail * m))
        self.constraints = sp.vstack(rows, format="csc")
        self.low, self.high = np.concatenate(low), np.concatenate(high)
        self.solver = osqp.OSQP()
        self.solver.setup(H, np.zeros(H.shape[0]), self.constraints, self.low, self.high, verbose=False,
                          warm_starting=self.warm, polishing=True, eps_abs=self.eps, eps_rel=self.eps,
                          max_iter=20_000)

    def solve(self, x0) -> Solution:
        """The QP from x̂ = x0: u_0*, the predicted trajectory and OSQP's verdict."""
        n, m, N = self.n, self.m, self.N
        low, high = self.low.copy(), self.high.copy()
        low[:n] = high[:n] = -np.asarray(x0, float)  # −x_0 = −x̂ in the first dynamics rows
        self.solver.update(l=low, u=high)
        if self.warm and self.last is not None and self.last.feasible:
            x_prev, u_prev = self.last.x_pred, self.last.u_pred
            x_guess = np.vstack([x_prev[1:], x_prev[-1:]])
            u_guess = np.vstack([u_prev[1:], u_prev[-1:]])
            self.solver.warm_start(x=np.concatenate([x_guess.ravel(), u_guess.ravel()]))
        result = self.solver.solve(raise_error=False)  # an infeasible QP is an answer here, not an error
        status = str(result.info.status)
        feasible = status in SOLVED and result.x is not None and np.all(np.isfinite(result.x))
        z = result.x if feasible else np.full((N + 1) * n + N * m, np.nan)
        x_pred, u_pred = z[: (N + 1) * n].reshape(N + 1, n), z[(N + 1) * n :].reshape(N, m)
        self.last = Solution(u_pred[0].copy(), x_pred, u_pred, bool(feasible), status, int(result.info.iter))
        return self.last


@dataclass(frozen=True)
class ClosedLoop:
    x: np.ndarray  # (T + 1, n)
    u: np.ndarray  # (T, m)
    feasible: np.ndarray  # (T,) bool: the QP was solved at that step
    iterations: np.ndarray  # (T,) OSQP iterations per step
    predictions: list[np.ndarray]  # each step's predicted states (the receding-horizon picture)


def closed_loop(mpc: MPC, step, x0, steps: int) -> ClosedLoop:
    """Receding horizon from x₀ (`receding_horizon`), collected: the states, inputs, verdicts and predictions.
    `step(x, u)` maps rows of states and inputs to the next states (the plant's own step)."""
    x, u, feasible, iterations, predictions = [np.asarray(x0, float)], [], [], [], []
    for it in receding_horizon(mpc, step, x0, steps):
        d = it.diagnostics
        u.append([d[f"u{i}"] for i in range(mpc.m)])
        x.append(step(x[-1][None], np.array(u[-1])[None])[0])
        feasible.append(d["feasible"])
        iterations.append(d["osqp_iterations"])
        predictions.append(it.trajectory)
    return ClosedLoop(np.array(x), np.array(u).reshape(-1, mpc.m), np.array(feasible, bool),
                      np.array(iterations, int), predictions)


def violations(x: np.ndarray, u: np.ndarray, x_low, x_high, u_low, u_high, tol: float = 1e-6) -> int:
    """Steps at which a state (after the start) or an input lies outside its box by more than tol."""
    bad_x = ((x[1:] < np.asarray(x_low) - tol) | (x[1:] > np.asarray(x_high) + tol)).any(axis=1)
    bad_u = ((u < np.asarray(u_low) - tol) | (u > np.asarray(u_high) + tol)).any(axis=1)
    return int((bad_x | bad_u).sum())


def loop_figures(x: np.ndarray, u: np.ndarray, Q: np.ndarray, R: np.ndarray, x_low, x_high, u_low, u_high,
                 infeasible: int) -> dict:
    """What summary.json's `mpc` block says of a closed loop, states x (T + 1, n) and inputs u (T, m): steps out of
    the boxes (`violations`), infeasible steps, max |u|, the realized cost Σ_{k<T} x_kᵀQx_k + u_kᵀRu_k (None if
    the loop diverged) and the final state."""
    finite = np.isfinite(x).all() and np.isfinite(u).all()
    cost = float(np.einsum("ki,ij,kj->", x[:-1], Q, x[:-1]) + np.einsum("ki,ij,kj->", u, R, u)) if finite else None
    return {"constraint_violations": violations(x, u, x_low, x_high, u_low, u_high),
            "infeasible_steps": int(infeasible), "max_abs_u": float(np.abs(u).max()) if len(u) else 0.0,
            "cost": cost, "final_state": [float(v) for v in x[-1]]}


def receding_horizon(mpc: MPC, step, x0, steps: int) -> Iterator[Iterate]:
    """The closed loop one MPC step at a time: iterate k holds the state x_k it solved from, the input applied
    (u_0*, held at 0 where the QP is infeasible), OSQP's verdict and iterations, and the predicted states as its
    trajectory (the receding-horizon picture). delta = ‖x_{k+1}‖∞, so a tolerance stops it at the origin."""
    x = np.asarray(x0, float)
    for k in range(steps):
        sol = mpc.solve(x)
        u = sol.u if sol.feasible else np.zeros(mpc.m)
        x_next = step(x[None], u[None])[0]
        yield Iterate(k=k + 1, delta=float(np.abs(x_next).max()),
                      diagnostics={"feasible": sol.feasible, "osqp_iterations": sol.iterations,
                                   **{f"x{i}": float(v) for i, v in enumerate(x)},
                                   **{f"u{i}": float(v) for i, v in enumerate(u)}},
                      trajectory=sol.x_pred)
        x = x_next
        if not np.all(np.isfinite(x)) or np.abs(x).max() > 1e6:
            return
