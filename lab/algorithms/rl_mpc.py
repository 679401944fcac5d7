"""MPC with a learned terminal value ("MPC + value function"), with the horizon N = 1.

The horizon-N problem min_u Σ_{k<N} ℓ(x_k, u_k) + γ V_θ(x_N) on the (wrong) model x_{k+1} = Â x_k + B̂ u_k becomes,
for N = 1 (x_0's stage cost does not depend on u),

    u(x) = argmin_{u_low ≤ u ≤ u_high}  R u² + γ V_θ(Â x + B̂ u),     V_θ(x) = xᵀ P_θ x + c_θ,

which for one input is the unconstrained minimizer clipped to the bound (`one_step_mpc`, equal to the QP's answer).
V_θ is the discounted cost-to-go of the sparse cost c(x) = 1 outside the box ‖x‖∞ ≤ ε and 0 inside (the reward
0 / −1 of the source), evaluated by LSTD(0) on the quadratic monomials and a constant from closed-loop episodes of
the true plant (Bradtke & Barto 1996):

    θ = (Σ_t φ(x_t) (φ(x_t) − γ φ(x_{t+1}))ᵀ)⁻¹ Σ_t φ(x_t) c(x_t),

P_θ projected on the positive semidefinite matrices (so that the problem stays convex), and the MPC built again:
approximate policy iteration with the MPC as the greedy step. The sums run over every episode so far (as NFQ
refits on every transition so far); over the last batch only (`refit_all=False`), the plain policy iteration,
the controllers alternate between good and bad ones from one fit to the next (see the lesson). The first episodes
are those of the controller the engineer has (the nominal MPC); exploration adds Gaussian noise to u. Each iterate
also tries its controller without noise from fixed starts. Source: the course's RL + MPC part ("MPC + value function", oscillating masses
with a sparse reward, a bad model, N = 10 and N = 1); S. J. Bradtke, A. G. Barto, "Linear least-squares algorithms
for temporal difference learning", Machine Learning 22, 1996.
"""

from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np
from pydantic import Field

from lab.algorithms.adp_lqr import quadratic_features, symmetric_from_weights
from lab.algorithms.iterate import Iterate
from lab.common.settings import Settings


class RLMPCSettings(Settings):
    """MPC with a learned terminal value on a plant with a model to get wrong."""

    section = "rl_mpc"

    horizon: int = Field(10, ge=1, le=50, description="horizon N of the nominal MPC (the learner's first "
                         "controller; its terminal cost is the stage cost's xᵀQx, as do-mpc's example)")
    model_stiffness: float = Field(0.6, gt=0, le=10, description="the MPC's model: spring stiffness, × the true one")
    model_mass: float = Field(1.4, gt=0, le=10, description="the MPC's model: mass, × the true one")
    epsilon: float = Field(0.1, gt=0, le=10, description="the sparse reward's box: 0 if ‖x‖∞ ≤ ε, −1 otherwise")
    iterations: int = Field(10, ge=1, le=100, description="fits of V_θ (policy-iteration steps)")
    episodes: int = Field(50, ge=1, le=2000, description="closed-loop episodes per fit")
    episode_steps: int = Field(50, ge=2, le=1000, description="steps per episode")
    noise: float = Field(0.1, ge=0, le=10, description="exploration: standard deviation added to u")
    start_width: float = Field(1.0, gt=0, le=4, description="episodes start uniformly in [−w, w] in every state")
    trials: int = Field(20, ge=1, le=500, description="fixed starts every controller is scored from (mean return)")
    refit_all: bool = Field(True, description="fit V_θ to every episode so far (off: to the last fit's episodes "
                            "only, the plain policy iteration)")
    fidelity_points: int = Field(0, ge=0, le=12, description="the combined picture: RL + MPC and the nominal MPCs "
                                 "again on this many models from the true one to 1.25 × the lesson's model error (0: "
                                 "off)")
    relabel: int = Field(0, ge=0, le=8, description="hindsight relabeling: goals per transition drawn from the states "
                         "its episode reached later (0: off); V_θ(x, g) is then goal-conditioned, used at g = 0")


Policy = Callable[[np.ndarray], np.ndarray]  # rows of states (E, n) → rows of inputs (E, m)
Step = Callable[[np.ndarray, np.ndarray], np.ndarray]


@dataclass(frozen=True)
class LearningSettings:
    iterations: int = 10
    episodes: int = 50  # closed-loop episodes per fit
    episode_steps: int = 50
    noise: float = 0.1  # exploration: u + noise · N(0, 1), clipped to the bound
    start_width: float = 1.0  # starts uniform in [−w, w]ⁿ
    epsilon: float = 0.1  # the target box ‖x‖∞ ≤ ε
    gamma: float = 0.95
    R: float = 0.01  # the input weight of the one-step problem
    refit_all: bool = True  # LSTD's sums over every episode so far (else over the last batch)
    relabel: int = 0  # hindsight goals per transition (0: none); V_θ(x, g) is then goal-conditioned


def sparse_cost(x: np.ndarray, epsilon: float) -> np.ndarray:
    """c(x) = 0 if ‖x‖∞ ≤ ε, else 1 (the source's reward is −c), for rows of states."""
    return (np.abs(x).max(axis=-1) > epsilon).astype(float)


def value_features(x: np.ndarray) -> np.ndarray:
    """φ(x) = [x_i x_j for i ≤ j, 1]."""
    return np.column_stack([quadratic_features(x), np.ones(len(x))])


def goal_features(x: np.ndarray, g: np.ndarray) -> np.ndarray:
    """φ(x, g) = φ([x; g]): the goal-conditioned value's features (hindsight relabeling)."""
    return value_features(np.column_stack([x, g]))


def is_goal_conditioned(theta: np.ndarray, n: int) -> bool:
    return len(theta) == (2 * n) * (2 * n + 1) // 2 + 1


def value(theta: np.ndarray, x: np.ndarray) -> np.ndarray:
    """V_θ(x) for rows of states (of the goal 0 for a goal-conditioned θ)."""
    x = np.atleast_2d(x)
    if is_goal_conditioned(theta, x.shape[1]):
        return goal_features(x, np.zeros_like(x)) @ theta
    return value_features(x) @ theta


def terminal_weight(theta: np.ndarray, n: int) -> np.ndarray:
    """P_θ of V_θ(x) = xᵀPx + c (for the goal 0: the x-block of a goal-conditioned θ), with its negative
    eigenvalues set to 0 (the one-step problem stays convex)."""
    d = 2 * n if is_goal_conditioned(theta, n) else n
    w, V = np.linalg.eigh(symmetric_from_weights(theta[:-1], d)[:n, :n])
    return (V * np.maximum(w, 0.0)) @ V.T


def hindsight(x: np.ndarray, goals: int, epsilon: float, rng: np.random.Generator):
    """Hindsight relabeling (Andrychowicz et al. 2017, the "future" strategy): each transition (x_t, x_{t+1}) of
    each episode (E, T + 1, n) again with `goals` goals g drawn from the states the same episode reached after
    it, and the cost of that goal, c = [‖x_t − g‖∞ > ε]. The plant does not depend on the goal, so every copy is
    a true transition of the goal-conditioned problem; reached goals make the sparse cost's zeros common.
    Returns (x, x_next, g, c) as rows, the original transitions first, with g = 0."""
    E, T1, n = x.shape
    T = T1 - 1
    t = np.arange(T)
    later = rng.integers(t[None, :, None] + 1, T1, size=(E, T, goals))  # an index after t, per copy
    g = np.take_along_axis(x[:, :, None, :], later[..., None], axis=1) if goals else np.zeros((E, T, 0, n))
    x_t, x_next = x[:, :-1], x[:, 1:]
    xs = np.concatenate([x_t[:, :, None], np.repeat(x_t[:, :, None], goals, axis=2)], axis=2)
    xn = np.concatenate([x_next[:, :, None], np.repeat(x_next[:, :, None], goals, axis=2)], axis=2)
    gs = np.concatenate([np.zeros((E, T, 1, n)), g], axis=2)
    c = (np.abs(xs - gs).max(axis=-1) > epsilon).astype(float)
    return xs.reshape(-1, n), xn.reshape(-1, n), gs.reshape(-1, n), c.ravel()


def lstd_sums(x: np.ndarray, x_next: np.ndarray, cost: np.ndarray, gamma: float,
              g: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """LSTD(0)'s sums over transitions (rows): M = Σ φ(x)(φ(x) − γφ(x′))ᵀ and b = Σ φ(x) c (with goals g: the
    features φ(x, g), φ(x′, g))."""
    if g is None:
        phi, phi_next = value_features(x), value_features(x_next)
    else:
        phi, phi_next = goal_features(x, g), goal_features(x_next, g)
    return phi.T @ (phi - gamma * phi_next), phi.T @ cost


def lstd_value(M: np.ndarray, b: np.ndarray) -> np.ndarray:
    """θ solving M θ = b (least squares if the data leave M singular)."""
    return np.linalg.lstsq(M, b, rcond=None)[0]


def one_step_mpc(A: np.ndarray, B: np.ndarray, R: float, P: np.ndarray, u_low, u_high) -> Policy:
    """u(x) = argmin_{u_low ≤ u ≤ u_high} R u² + (Ax + Bu)ᵀ P (Ax + Bu) for one input: the minimizer of a convex
    parabola over an interval is its vertex clipped to the interval, −(R + BᵀPB)⁻¹ BᵀPA x clipped."""
    if B.shape[1] != 1:
        raise ValueError("one_step_mpc: the clipped vertex is the QP's answer for one input only")
    gain = (B.T @ P @ A) / (R + (B.T @ P @ B).item())  # (1, n)
    return lambda x: np.clip(-x @ gain.T, u_low, u_high)


def episodes(step: Step, policy: Policy, starts: np.ndarray, steps: int, u_low, u_high, noise: float = 0.0,
             rng: np.random.Generator | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The closed loops from every start at once: states (E, T + 1, n) and inputs (E, T, m)."""
    x, us = [np.asarray(starts, float)], []
    for _ in range(steps):
        u = policy(x[-1])
        if noise:
            u = np.clip(u + noise * rng.standard_normal(u.shape), u_low, u_high)
        us.append(u)
        x.append(step(x[-1], u))
    return np.stack(x, axis=1), np.stack(us, axis=1)


def returns(x: np.ndarray, epsilon: float) -> np.ndarray:
    """Σ_t r(x_t) over t < T for each episode, r = −c: minus the steps spent outside the box."""
    return -sparse_cost(x[:, :-1], epsilon).sum(axis=1)


def run(step: Step, A_hat: np.ndarray, B_hat: np.ndarray, u_low, u_high, first_policy: Policy,
        trial_starts: np.ndarray, settings: LearningSettings, rng: np.random.Generator) -> Iterator[Iterate]:
    """Iterate j: θ_j fitted to the episodes of the controller before it (the nominal MPC's for j = 1), its P_θ,
    the mean training return (with noise) and the mean return of its one-step MPC from `trial_starts`."""
    s, n = settings, A_hat.shape[0]
    d = (2 * n) * (2 * n + 1) // 2 + 1 if s.relabel else n * (n + 1) // 2 + 1
    policy, theta, M, b = first_policy, np.zeros(d), np.zeros((d, d)), np.zeros(d)
    for j in range(1, s.iterations + 1):
        starts = rng.uniform(-s.start_width, s.start_width, (s.episodes, n))
        x, _ = episodes(step, policy, starts, s.episode_steps, u_low, u_high, s.noise, rng)
        if s.relabel:
            xs, xn, g, c = hindsight(x, s.relabel, s.epsilon, rng)
            M_batch, b_batch = lstd_sums(xs, xn, c, s.gamma, g)
        else:
            M_batch, b_batch = lstd_sums(x[:, :-1].reshape(-1, n), x[:, 1:].reshape(-1, n),
                                         sparse_cost(x[:, :-1], s.epsilon).ravel(), s.gamma)
        M, b = (M + M_batch, b + b_batch) if s.refit_all else (M_batch, b_batch)
        theta_next = lstd_value(M, b)
        P = terminal_weight(theta_next, n)
        policy = one_step_mpc(A_hat, B_hat, s.R, s.gamma * P, u_low, u_high)
        trial, _ = episodes(step, policy, trial_starts, s.episode_steps, u_low, u_high)
        delta, theta = float(np.abs(theta_next - theta).max()), theta_next
        yield Iterate(k=j, delta=delta, theta=theta, P=P,
                      diagnostics={"episode_return": float(returns(x, s.epsilon).mean()),
                                   "greedy_return": float(returns(trial, s.epsilon).mean())})

