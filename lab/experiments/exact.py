"""The exact reference: Q* of a 2-D discrete-action problem from fuzzy Q-iteration on a fine grid, and what the
approximate solutions measure against it.

Fuzzy Q-iteration on 401 × 201 centers, iterated until ‖θ_{ℓ+1} − θ_ℓ‖∞ ≤ 1e-6, stands in for Q* of the lesson's
problem: the same plant (and action hold), reward, γ and actions. It is computed once per problem and kept on disk
(lab/experiments/cache.py: one .npz with its settings), so that every run, tab and worker of a server shares it.

The bounds of the theory (Buşoniu, Ernst, De Schutter, Babuška, "Approximate dynamic programming with a fuzzy
parameterization", Automatica 46(5), 2010, Thm. 8; the course's Part II): if some θ' represents Q* within ε,
‖Q* − Fθ'‖∞ ≤ ε, then fuzzy Q-iteration's fixed point θ* and its greedy policy ĥ* satisfy

    ‖Q* − Fθ*‖∞ ≤ 2ε / (1 − γ),        ‖Q* − Q^ĥ*‖∞ ≤ 4ε / (1 − γ)².

Here θ' = P Q*, Q* read at the basis' centers (interpolation reproduces its centers' values), so
ε = ‖Q* − F P Q*‖∞: an ε that some θ' achieves (the bounds hold with it), at most twice the smallest one. A bound
is vacuous when it is at least the widest gap two returns can have, (ρ_max − ρ_min) / (1 − γ). Sup norms are taken
over the points of `error_points` (a sub-grid of the reference's centers, where Q* is its own value).
"""

import threading
import time
from collections import OrderedDict
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import scipy.sparse as sp

from lab.algorithms.problem import Problem
from lab.algorithms.q_iteration import bellman_backup_t, transition_model
from lab.approximators import Grid, Interpolation
from lab.experiments.cache import cached, key_of

REFERENCE_SHAPE = (401, 201)
REFERENCE_TOL = 1e-6
MAX_SWEEPS = 40_000  # γ = 0.999 needs about 20 000
sweep = bellman_backup_t.reference  # type: ignore[attr-defined]
FORMAT = 1  # bump when what a cached reference holds (or how it is computed) changes
_MEMORY: OrderedDict = OrderedDict()  # key → Reference, the last few of this process
_MEMORY_LOCK = threading.Lock()


def unavailable(exp) -> str | None:
    """Why the lesson's problem has no exact reference (None when it has one)."""
    system = exp.system
    if not exp.config.spec.family.controls or not exp.discrete_problem:
        return "the exact reference is for the Q-function lessons"
    if len(system.x_low) != 2:
        return f"the exact reference needs a plant of 2 states ({exp.config.system} has {len(system.x_low)})"
    if exp.is_actor_critic:
        return "actor-critic's actions are continuous: its policy has no Q-function to compare"
    if not exp.config.gamma < 1:
        return "the exact reference needs γ < 1"
    return None


@dataclass(frozen=True, eq=False)
class Reference:
    """Q* on the reference grid: theta[i, j] = Q*(x_i, u_j), with the settings it was computed for."""

    settings: dict
    theta: np.ndarray  # (n, m)
    sweeps: int
    delta: float  # the last sweep's ‖θ_{ℓ+1} − θ_ℓ‖∞
    seconds: float  # what computing it took

    @cached_property
    def basis(self) -> Interpolation:
        s = self.settings
        return Interpolation(Grid(np.array(s["low"]), np.array(s["high"]), tuple(s["grid"])))

    @property
    def grid(self) -> Grid:
        return self.basis.grid

    @property
    def gamma(self) -> float:
        return float(self.settings["gamma"])

    def q(self, x: np.ndarray) -> np.ndarray:
        """Q*(x, u_j) by interpolation on the reference grid, shape (N, m)."""
        return np.asarray(self.basis.features(x) @ self.theta)

    @cached_property
    def V(self) -> np.ndarray:
        return self.theta.max(axis=1)

    def error_points(self, stride: int = 2) -> np.ndarray:
        """Every `stride`-th center of the reference grid along each axis (both ends kept when the size allows)."""
        return Grid(self.grid.low, self.grid.high, tuple((n - 1) // stride + 1 for n in self.grid.shape)).centers


def settings_of(exp) -> dict:
    """What the reference of an experiment's problem depends on (its cache key)."""
    cfg, system = exp.config, exp.system
    plant, hold = system.held
    return {"format": FORMAT, "plant": cfg.system, "plant_params": [float(p) for p in plant.compiled_params()],
            "dt": float(system.dt), "hold": int(hold),
            "reward": cfg.reward.model_dump(mode="json"), "gamma": float(cfg.gamma),
            "actions": [float(a) for a in cfg.actions], "grid": list(REFERENCE_SHAPE), "tol": REFERENCE_TOL,
            "low": [float(v) for v in system.x_low], "high": [float(v) for v in system.x_high]}


def reference(exp) -> Reference:
    """The exact reference of the experiment's problem: from this process's memory, else from the disk cache, else
    computed (and cached; lab/experiments/cache.py). One process computes a given reference at a time."""
    reason = unavailable(exp)
    if reason:
        raise ValueError(reason)
    settings = settings_of(exp)
    key = key_of(settings)
    with _MEMORY_LOCK:
        if key in _MEMORY:
            _MEMORY.move_to_end(key)
            return _MEMORY[key]

    def compute() -> dict[str, np.ndarray]:
        r = solve(exp.problem, settings)
        return {"theta": r.theta, "sweeps": np.array(r.sweeps), "delta": np.array(r.delta),
                "seconds": np.array(r.seconds)}

    f = cached("reference", settings, compute)
    ref = Reference(settings, f["theta"], int(f["sweeps"]), float(f["delta"]), float(f["seconds"]))
    with _MEMORY_LOCK:
        _MEMORY[key] = ref
        while len(_MEMORY) > 4:
            _MEMORY.popitem(last=False)
    return ref


def solve(problem: Problem, settings: dict) -> Reference:
    """Fuzzy Q-iteration on the reference grid until δ ≤ tol, θ_{ℓ+1} = R + γ Φ' max_u' θ_ℓ: the lab's own sweep,
    its reference implementation (a grader's plugged-in student function never computes the reference)."""
    t0 = time.perf_counter()
    basis = Interpolation(Grid(np.array(settings["low"]), np.array(settings["high"]), tuple(settings["grid"])))
    phi_next, R = transition_model(problem, basis)
    gamma, tol = problem.gamma, settings["tol"]
    R_t = np.ascontiguousarray(R.T)  # (m, n)
    theta_t = np.zeros_like(R_t)
    for sweeps in range(1, MAX_SWEEPS + 1):
        theta_next = sweep(theta_t, phi_next, R_t, gamma)
        delta = float(np.abs(theta_next - theta_t).max())
        theta_t = theta_next
        if delta <= tol:
            break
    return Reference(settings, np.ascontiguousarray(theta_t.T), sweeps, delta, time.perf_counter() - t0)


def evaluate_policy(ref: Reference, problem: Problem, h_index: np.ndarray, tol: float = REFERENCE_TOL) -> np.ndarray:
    """Q^h on the reference grid for a policy given by its action index at each reference center:
    Q^h(x_i, u_j) = ρ(x_i, u_j) + γ Σ_i' φ_i'(f(x_i, u_j)) Q^h(x_i', h(x_i')), by iterating on V^h = Q^h(·, h)."""
    phi_next, R = transition_model(problem, ref.basis)
    n, m = R.shape
    rows = h_index * n + np.arange(n)  # row j·n + i of Φ' is (x_i, u_j)
    P_h, r_h = phi_next[rows], R[np.arange(n), h_index]
    v = np.zeros(n)
    for _ in range(MAX_SWEEPS):
        v_next = r_h + ref.gamma * (P_h @ v)
        done = np.abs(v_next - v).max() <= tol
        v = v_next
        if done:
            break
    return R + ref.gamma * np.asarray(phi_next @ v).reshape(m, n).T


@dataclass(frozen=True)
class Bounds:
    """The fuzzy Q-iteration bounds for a representation error ε, and the widest possible gap between returns."""

    epsilon: float
    gamma: float
    return_span: float  # (ρ_max − ρ_min) / (1 − γ)

    @property
    def q_error(self) -> float:
        """‖Q* − Fθ*‖∞ ≤ 2ε / (1 − γ)."""
        return 2 * self.epsilon / (1 - self.gamma)

    @property
    def suboptimality(self) -> float:
        """‖Q* − Q^ĥ*‖∞ ≤ 4ε / (1 − γ)²."""
        return 4 * self.epsilon / (1 - self.gamma) ** 2

    def vacuous(self, bound: float) -> bool:
        return bound >= self.return_span


def api_bound(epsilon: float, gamma: float) -> float:
    """Approximate policy iteration: limsup_ℓ ‖Q* − Q^{h_ℓ}‖∞ ≤ 2γε / (1 − γ)² when every policy evaluation is within
    ε, ‖Q̂_ℓ − Q^{h_ℓ}‖∞ ≤ ε (Bertsekas & Tsitsiklis 1996, Prop. 6.2; the course's Part II)."""
    return 2 * gamma * epsilon / (1 - gamma) ** 2


class Comparison:
    """An experiment's iterates measured against its problem's exact reference, on the reference's error points."""

    def __init__(self, exp, ref: Reference):
        self.exp, self.ref = exp, ref
        dense = not sp.issparse(exp.basis.features(ref.grid.centers[:1]))
        self.points = ref.error_points(4 if dense else 2)
        self.q_star = ref.q(self.points)
        self.v_star = self.q_star.max(axis=1)
        self.h_star = self.q_star.argmax(axis=1)
        self.phi = exp.basis.features(self.points)

    def q_hat(self, theta: np.ndarray) -> np.ndarray:
        return np.asarray(self.phi @ theta)

    def errors(self, theta: np.ndarray) -> dict[str, float]:
        """‖Q̂ − Q*‖∞, ‖V̂ − V*‖∞ and the fraction of states whose greedy action differs from the reference's."""
        q = self.q_hat(theta)
        return {"error_q": float(np.abs(q - self.q_star).max()),
                "error_v": float(np.abs(q.max(axis=1) - self.v_star).max()),
                "policy_differs": float((q.argmax(axis=1) != self.h_star).mean())}

    @cached_property
    def epsilon(self) -> float:
        """‖Q* − F P Q*‖∞ for an interpolation basis (Q* read at its centers); for other bases, the sup error of
        Q*'s least-squares fit on the error points (an ε that some θ' achieves, as the bound asks)."""
        basis = self.exp.basis
        if isinstance(basis, Interpolation):
            theta = self.ref.q(basis.centers)
        else:
            phi = self.phi.toarray() if sp.issparse(self.phi) else self.phi
            theta = np.linalg.lstsq(phi, self.q_star, rcond=None)[0]
        return float(np.abs(self.q_hat(theta) - self.q_star).max())

    @cached_property
    def bounds(self) -> Bounds:
        r = self.ref_rewards
        return Bounds(self.epsilon, self.ref.gamma, float(r.max() - r.min()) / (1 - self.ref.gamma))

    @cached_property
    def ref_rewards(self) -> np.ndarray:
        """ρ(x, u_j) at the error points (what bounds the returns' gap)."""
        p, m = self.points, self.exp.problem.n_actions
        xs, us = np.tile(p, (m, 1)), np.repeat(self.exp.problem.actions, len(p), axis=0)
        return self.exp.problem.transition(xs, us)[1]

    @cached_property
    def on_plot_grid(self) -> tuple[np.ndarray, np.ndarray]:
        """V* and the exact greedy action index on the experiment's plot grid (the page's and the recording's maps)."""
        grid = self.exp.plot_grid
        q = self.ref.q(grid.centers)
        return q.max(axis=1).reshape(grid.shape), q.argmax(axis=1).reshape(grid.shape)

    def page_data(self) -> dict:
        """What the page draws beside a run (sent once from the run's worker): V* and h* on the plot grid, ε and the
        bound known before the run ends (fuzzy Q-iteration's; LSPI's needs its final policy), the reference itself."""
        v_star, h_star = self.on_plot_grid
        fuzzy = self.exp.config.algorithm.name == "fuzzy_q_iteration"
        b = self.bounds
        return {"V": v_star, "h": h_star, "epsilon": self.epsilon if fuzzy else None,
                "bound_q": b.q_error if fuzzy else None, "return_span": b.return_span,
                "return_exact": self.exact_rollout.discounted_return,
                "grid": self.ref.grid.shape, "sweeps": self.ref.sweeps, "seconds": self.ref.seconds}

    @cached_property
    def exact_rollout(self):
        """The exact greedy policy's rollout from the lesson's start, on the plant the lesson rolls out on."""
        from lab.algorithms.evaluation import evaluate_many

        exp, ref, e = self.exp, self.ref, self.exp.config.evaluation
        actions = exp.problem.actions
        return evaluate_many(exp.system, lambda x: actions[ref.q(x).argmax(axis=1)], exp.reward,
                             np.array([e.initial_state], float), e.duration_s, exp.config.gamma, exp.goal,
                             e.hold_s)[0]

    def q_at_reference_centers(self, theta: np.ndarray, chunk: int = 8192) -> np.ndarray:
        """Q̂ at every reference center (in chunks: a dense basis' features of 80 601 states would take 80 MB)."""
        centers = self.ref.grid.centers
        return np.concatenate([np.asarray(self.exp.basis.features(centers[i:i + chunk]) @ theta)
                               for i in range(0, len(centers), chunk)])

    def final(self, theta: np.ndarray, rollout=None) -> dict:
        """summary.json's `reference`: the reference itself, the final iterate's errors, its greedy policy's measured
        sub-optimality ‖Q* − Q^ĥ‖∞ (ĥ evaluated on the reference grid), the bound of the theory for the algorithm
        (vacuous or not; None where the course gives none), and the exact policy's return from the lesson's start
        beside the approximate one's.

        Fuzzy Q-iteration: ‖Q* − Fθ*‖∞ ≤ 2ε/(1 − γ) and the sub-optimality ≤ 4ε/(1 − γ)², ε = ‖Q* − FPQ*‖∞.
        LSPI: the sub-optimality ≤ 2γε/(1 − γ)², ε = ‖Q̂ − Q^ĥ‖∞ the final policy's evaluation error (the policies
        have settled when LSPI stops on δ; over a cycle, the bound needs the largest ε of the cycle)."""
        exp, ref, exact_rollout = self.exp, self.ref, self.exact_rollout
        q_hat = self.q_at_reference_centers(theta)
        q_h = evaluate_policy(ref, exp.problem, q_hat.argmax(axis=1))
        span = self.bounds.return_span
        out = {"grid": list(ref.grid.shape), "sweeps": ref.sweeps, "delta": ref.delta,
               "seconds": round(ref.seconds, 3), "error_points": len(self.points), **self.errors(theta),
               "suboptimality": float(np.abs(ref.theta - q_h).max()), "return_span": span,
               "return_exact": exact_rollout.discounted_return, "success_exact": exact_rollout.success,
               "return": None if rollout is None else rollout.discounted_return}
        name, gamma = exp.config.algorithm.name, ref.gamma
        if name == "fuzzy_q_iteration":
            b = self.bounds
            out.update(epsilon=self.epsilon, epsilon_is="‖Q* − FPQ*‖∞ (Q* interpolated from the basis' centers)",
                       bound_q=b.q_error, bound_suboptimality=b.suboptimality)
        elif name == "lspi":
            epsilon = float(np.abs(q_hat - q_h).max())
            out.update(epsilon=epsilon, epsilon_is="‖Q̂ − Q^ĥ‖∞ (the final policy's evaluation error)", bound_q=None,
                       bound_suboptimality=api_bound(epsilon, gamma))
        else:
            out.update(epsilon=None, epsilon_is=f"the course gives no ∞-norm bound for {name}", bound_q=None,
                       bound_suboptimality=None)
        for bound in ("bound_q", "bound_suboptimality"):
            out[f"{bound}_vacuous"] = None if out[bound] is None else out[bound] >= span
        return out


def order(sizes, errors) -> float:
    """The measured order p of error ≈ C·N^p against the number of basis functions N (a least-squares line in
    log-log)."""
    return float(np.polyfit(np.log(np.asarray(sizes, float)), np.log(np.asarray(errors, float)), 1)[0])

