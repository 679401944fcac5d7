"""Optimal trajectories from Pontryagin's necessary conditions, solved as two-point boundary value problems.

For ẋ = f(x, u) affine in the input, f = f₀(x) + g(x) u, |u| ≤ ū, and the cost
J = x(t_f)ᵀ S x(t_f) + ∫₀^{t_f} (xᵀQx + R u²) dt, the Hamiltonian H = xᵀQx + R u² + λᵀ f(x, u) gives

    ẋ = f(x, u*),    λ̇ = −∂H/∂x = −(2Qx + (∂f/∂x)ᵀ λ),    u* = clip(−λᵀ g(x) / (2R), −ū, ū),
    x(0) = x₀,       λ(t_f) = 2 S x(t_f).

`optimal_trajectory` solves this BVP with scipy.integrate.solve_bvp, from the LQR closed loop (λ = 2Px) as the
first guess, and by continuation in the start (α x₀, α = ½ … 1, each solution the next one's guess) where the
direct solve fails. `optimality_residuals` checks a solution against the conditions. Source: the course's
optSF study (optimal trajectories regressed into a state feedback); Bryson & Ho, Applied Optimal Control (1975).
"""

from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.integrate import solve_bvp

CONTINUATION = (0.5, 0.6, 0.7, 0.8, 0.9, 1.0)


@dataclass(frozen=True)
class OptimalProblem:
    """The plant (its `dynamics` and `input_gain` g(x)), the weights, the input bound and the horizon."""

    plant: Any  # a Plant with `dynamics(x, u)` and `input_gain(x)` (lab/systems/wheeled_pendulum.py)
    Q: np.ndarray
    R: float
    S: np.ndarray
    u_max: float
    t_f: float

    def control(self, x: np.ndarray, lam: np.ndarray) -> np.ndarray:
        """u* = clip(−λᵀ g(x) / (2R)): H's minimizer over the bounded input (H is convex in u)."""
        return np.clip(-(lam * self.plant.input_gain(x)).sum(axis=1) / (2 * self.R), -self.u_max, self.u_max)

    def state_jacobian(self, x: np.ndarray, u: np.ndarray, h: float = 1e-6) -> np.ndarray:
        """∂f/∂x (N, n, n) by central differences, u held."""
        n = x.shape[1]
        out = np.empty((len(x), n, n))
        for i in range(n):
            e = np.zeros(n)
            e[i] = h
            out[:, :, i] = (self.plant.dynamics(x + e, u[:, None]) - self.plant.dynamics(x - e, u[:, None])) / (2 * h)
        return out

    def hamiltonian_flow(self, t: np.ndarray, y: np.ndarray) -> np.ndarray:
        """(ẋ, λ̇) at the nodes, y = (x, λ) of shape (2n, N)."""
        n = len(y) // 2
        x, lam = y[:n].T, y[n:].T
        u = self.control(x, lam)
        lam_dot = -(2 * x @ self.Q + np.einsum("kij,ki->kj", self.state_jacobian(x, u), lam))
        return np.vstack([self.plant.dynamics(x, u[:, None]).T, lam_dot.T])

    def boundary(self, x0: np.ndarray):
        n = len(x0)
        return lambda ya, yb: np.concatenate([ya[:n] - x0, yb[n:] - 2 * self.S @ yb[:n]])

    def cost(self, t: np.ndarray, x: np.ndarray, u: np.ndarray) -> float:
        """x(t_f)ᵀ S x(t_f) + ∫ (xᵀQx + R u²) dt by the trapezoid rule on the samples."""
        running = np.einsum("ki,ij,kj->k", x, self.Q, x) + self.R * u**2
        return float(np.trapezoid(running, t) + x[-1] @ self.S @ x[-1])


@dataclass(frozen=True)
class OptimalTrajectory:
    x0: np.ndarray
    t: np.ndarray  # (N,) a fine sampling of [0, t_f]
    x: np.ndarray  # (N, n)
    lam: np.ndarray  # (N, n)
    u: np.ndarray  # (N,)
    cost: float
    solution: Any  # scipy's BVP result (its `sol` interpolates the solution)


def optimal_trajectory(problem: OptimalProblem, x0, lqr_gain: np.ndarray, riccati: np.ndarray, nodes: int = 201,
                       tol: float = 1e-6, samples: int = 2001) -> OptimalTrajectory | None:
    """The optimal trajectory from x₀: solve_bvp from the LQR guess, else by continuation from ½ x₀; None if
    neither converges."""
    x0 = np.asarray(x0, float)
    t = np.linspace(0.0, problem.t_f, nodes)
    solution = _solve(problem, x0, t, _lqr_guess(problem, x0, t, lqr_gain, riccati), tol)
    if solution is None:
        for alpha in CONTINUATION:
            guess = (_lqr_guess(problem, alpha * x0, t, lqr_gain, riccati) if solution is None
                     else solution.sol(t))
            solution = _solve(problem, alpha * x0, t, guess, tol)
            if solution is None:
                return None
    ts = np.linspace(0.0, problem.t_f, samples)
    y = solution.sol(ts)
    n = len(x0)
    x, lam = y[:n].T, y[n:].T
    u = problem.control(x, lam)
    return OptimalTrajectory(x0, ts, x, lam, u, problem.cost(ts, x, u), solution)


def _solve(problem: OptimalProblem, x0, t, guess, tol):
    with np.errstate(all="ignore"):  # a diverging iterate overflows on its way to being refused
        sol = solve_bvp(problem.hamiltonian_flow, problem.boundary(x0), t, guess, tol=tol, max_nodes=20_000)
    return sol if sol.status == 0 else None


def _lqr_guess(problem: OptimalProblem, x0, t, K, P) -> np.ndarray:
    """The LQR closed loop (saturated) from x₀ on the nodes, with λ = 2Px."""
    xs = [np.asarray(x0, float)]
    for dt in np.diff(t):
        x = xs[-1][None]
        u = np.clip(-x @ K.T, -problem.u_max, problem.u_max)
        k1 = problem.plant.dynamics(x, u)
        k2 = problem.plant.dynamics(x + dt / 2 * k1, u)
        k3 = problem.plant.dynamics(x + dt / 2 * k2, u)
        k4 = problem.plant.dynamics(x + dt * k3, u)
        xs.append((x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4))[0])
    X = np.array(xs)
    return np.vstack([X.T, (2 * X @ P).T])


def optimality_residuals(problem: OptimalProblem, traj: OptimalTrajectory) -> dict[str, float]:
    """How far a solution is from Pontryagin's conditions: ∂H/∂u = 2Ru + λᵀg on the unsaturated samples, the
    state and costate equations' residual (solve_bvp's relative residual on its mesh, and, independently, the
    defect of one RK4 step of the flow between the fine samples per unit time, relative to the sizes of x and λ),
    and the two boundary conditions."""
    g = problem.plant.input_gain(traj.x)
    free = np.abs(traj.u) < problem.u_max - 1e-9
    stationarity = np.abs(2 * problem.R * traj.u + (traj.lam * g).sum(axis=1))[free]
    # independent of the collocation: from each sample, one RK4 step of the Hamiltonian flow lands on the next
    y = np.vstack([traj.x.T, traj.lam.T])
    dt = np.diff(traj.t)
    flow = problem.hamiltonian_flow
    k1 = flow(traj.t[:-1], y[:, :-1])
    k2 = flow(traj.t[:-1], y[:, :-1] + dt / 2 * k1)
    k3 = flow(traj.t[:-1], y[:, :-1] + dt / 2 * k2)
    k4 = flow(traj.t[:-1], y[:, :-1] + dt * k3)
    defect = y[:, 1:] - (y[:, :-1] + dt / 6 * (k1 + 2 * (k2 + k3) + k4))
    scale = 1 + np.abs(y).max(axis=1, keepdims=True)
    return {"stationarity": float(stationarity.max()) if stationarity.size else 0.0,
            "flow": float((np.abs(defect) / scale).max() / dt.max()),
            "dynamics": float(np.max(traj.solution.rms_residuals)),
            "initial": float(np.abs(traj.x[0] - traj.x0).max()),
            "terminal": float(np.abs(traj.lam[-1] - 2 * problem.S @ traj.x[-1]).max())}


def closed_loop_cost(problem: OptimalProblem, policy, x0, dt: float = 1e-3, hold: float | None = None,
                     steps: int | None = None) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
    """A state feedback u = policy(x) in closed loop from x₀ (see `closed_loops`): its cost, times, states, inputs."""
    J, t, x, u = closed_loops(problem, policy, np.asarray(x0, float)[None], dt, hold, steps)
    return float(J[0]), t, x[0], u[0]


def closed_loops(problem: OptimalProblem, policy, x0: np.ndarray, dt: float = 1e-3, hold: float | None = None,
                 steps: int | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """A state feedback u = policy(x) (rows → (rows, 1)) in closed loop from each row of x₀ over [0, t_f] (or
    `steps` steps of dt), all at once, integrated by RK4 steps of dt. hold = 0: continuous-time control, u(x)
    evaluated at every RK4 stage (ẋ = f(x, u(x)) integrated as one vector field); hold = None: recomputed at the
    start of every step and held over it; hold > 0: recomputed every `hold` seconds and held (a sampled
    controller, zero-order hold). u is clipped to ±ū. Returns the costs over [0, t_f] (as the BVP's), the times,
    the states (S, T, n) and the inputs (S, T) at the steps' starts."""
    steps = int(round(problem.t_f / dt)) if steps is None else steps
    every = 1 if not hold else max(1, int(round(hold / dt)))
    continuous = hold == 0
    S, n = x0.shape
    x = np.empty((S, steps + 1, n))
    u = np.empty((S, steps + 1))
    x[:, 0] = x0
    f = problem.plant.dynamics
    with np.errstate(all="ignore"):
        for k in range(steps + 1):
            xk = x[:, k]
            u[:, k] = np.clip(policy(xk)[:, 0], -problem.u_max, problem.u_max) if k % every == 0 else u[:, k - 1]
            if k == steps:
                break
            uk = u[:, k : k + 1]

            def u_at(x_stage):
                return np.clip(policy(x_stage), -problem.u_max, problem.u_max) if continuous else uk

            k1 = f(xk, uk)
            k2 = f(xk + dt / 2 * k1, u_at(xk + dt / 2 * k1))
            k3 = f(xk + dt / 2 * k2, u_at(xk + dt / 2 * k2))
            k4 = f(xk + dt * k3, u_at(xk + dt * k3))
            x[:, k + 1] = xk + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    t = np.arange(steps + 1) * dt
    w = t <= problem.t_f + dt / 2
    costs = np.array([problem.cost(t[w], x[s, w], u[s, w]) for s in range(S)])
    return costs, t, x, u
