"""Adaptive dynamic programming for LQR: the Riccati solution learned from measured data.

Control convention, as in `lqr.py`: a COST is minimized, u = −K x. The learners see a
simulator only through `measure(x, u) -> (r, x_next)` (batched rows, r the RL-sign reward
−xᵀQx − uᵀRu); they never read A. Each iteration draws `samples` states x_k uniformly from
the box |x_i| ≤ state_scale (the collocation set Ω of Al-Tamimi et al.), applies
u_k = −K_j x_k + σ ε_k with ε_k ~ N(0, I), and measures (r_k, x_{k+1}).

- `q_policy_iteration` (Bradtke, Ydstie & Barto) uses neither A nor B, and needs a stabilizing K_0.
- `q_value_iteration` (Werbos's action-dependent HDP) uses neither A nor B, and no stabilizing K_0.
- `hdp` (heuristic dynamic programming, value iteration with a critic and an actor;
  Al-Tamimi, Lewis & Abu-Khalaf) may use the input matrix B = g(x), not the drift A.
"""

from collections.abc import Callable, Iterator

import numpy as np

from lab.algorithms.errors import (
    Diverged,
    NotPersistentlyExciting,
    NotStabilizing,
    Singular,
)
from lab.algorithms.iterate import Iterate

Measure = Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]
CONDITION_LIMIT = 1e10


def quadratic_features(z: np.ndarray) -> np.ndarray:
    """φ(z) = [z_i z_j for i ≤ j], the quadratic monomials of each row of z: (N, d) → (N, d(d+1)/2)."""
    i, j = np.triu_indices(z.shape[1])
    return z[:, i] * z[:, j]


def symmetric_from_weights(w: np.ndarray, d: int) -> np.ndarray:
    """The symmetric H with zᵀHz = φ(z)ᵀw: H_ii = w_ii, H_ij = H_ji = w_ij / 2."""
    i, j = np.triu_indices(d)
    H = np.zeros((d, d))
    H[i, j] = w
    return (H + H.T) / 2


def weights_from_symmetric(H: np.ndarray) -> np.ndarray:
    """The w with φ(z)ᵀw = zᵀHz (the inverse of `symmetric_from_weights`): w_ii = H_ii, w_ij = 2 H_ij."""
    i, j = np.triu_indices(H.shape[0])
    return np.where(i == j, 1.0, 2.0) * H[i, j]


def condition(M: np.ndarray) -> float:
    s = np.linalg.svd(M, compute_uv=False)
    return float(s[0] / s[-1]) if M.shape[0] >= M.shape[1] and s[-1] > 0 else np.inf


def check_excitation(Phi: np.ndarray, what: str) -> None:
    """Refuse data whose features φ do not span every direction of the basis (rank-deficient Φ)."""
    cond = condition(Phi)
    if cond > CONDITION_LIMIT:
        raise NotPersistentlyExciting(
            f"{what}: the data are not persistently exciting — the {Phi.shape[0]} samples of the {Phi.shape[1]} "
            f"basis functions have condition number {cond:.3g} (at most {CONDITION_LIMIT:.0e} allowed). "
            "Raise the exploration noise lqr.noise or lqr.samples_per_iter.", cond, CONDITION_LIMIT)


def least_squares(M: np.ndarray, y: np.ndarray, what: str) -> np.ndarray:
    """argmin_w ||M w − y||², refusing a singular M (a Bellman equation with no unique solution)."""
    cond = condition(M)
    if cond > CONDITION_LIMIT:
        raise Singular(f"{what}: the least-squares problem is singular (condition number {cond:.3g})", cond,
                       CONDITION_LIMIT)
    return np.linalg.lstsq(M, y, rcond=None)[0]


def explore(measure: Measure, K: np.ndarray, samples: int, state_scale: float, noise: float,
            rng: np.random.Generator) -> tuple[np.ndarray, ...]:
    """One batch of experiments: x ~ U(Ω), u = −Kx + σε, (r, x') measured."""
    m, n = K.shape
    x = rng.uniform(-state_scale, state_scale, size=(samples, n))
    u = -x @ K.T + noise * rng.standard_normal((samples, m))
    r, x_next = measure(x, u)
    return x, u, np.asarray(r, float), np.asarray(x_next, float)


def q_policy_iteration(measure: Measure, n: int, m: int, K0, gamma: float = 1.0, noise: float = 0.1,
                       samples: int = 100, state_scale: float = 1.0,
                       rng: np.random.Generator | None = None) -> Iterator[Iterate]:
    """Q-function policy iteration for LQR from data (Bradtke, Ydstie & Barto 1994).

    Policy evaluation: Q_K(x, u) = zᵀHz with z = [x; u] solves the Q-Bellman equation

        zᵀ H z = c(x, u) + γ z'ᵀ H z',   z' = [x'; −K x'],

    which is linear in the weights w of the quadratic basis φ(z): (φ(z) − γφ(z'))ᵀ w = c,
    solved by least squares over the batch. Improvement: K_{j+1} = H_uu⁻¹ H_ux. The Iterate
    holds P_j = [I; −K_j]ᵀ H [I; −K_j] (the value matrix of K_j) and K = K_{j+1}; delta =
    ||K_{j+1} − K_j||_F. Needs a stabilizing K_0. With σ = 0 the inputs are a linear function
    of the states, φ(z) spans too few directions and the least squares is singular: the
    exploration noise is what makes the data persistently exciting.

    Source: S. J. Bradtke, B. E. Ydstie, A. G. Barto, "Adaptive linear quadratic control
    using policy iteration", ACC 1994.
    """
    rng = rng or np.random.default_rng(0)
    K = np.array(K0, float).reshape(m, n)
    k = 0
    while True:
        x, u, r, x_next = explore(measure, K, samples, state_scale, noise, rng)
        z = np.hstack([x, u])
        z_next = np.hstack([x_next, -x_next @ K.T])
        phi = quadratic_features(z)
        check_excitation(phi, f"Q-function evaluation of K_{k}")
        w = least_squares(phi - gamma * quadratic_features(z_next), -r,
                          f"Q-function evaluation of K_{k}: K_{k} does not stabilize the plant (policy iteration "
                          "needs a stabilizing lqr.initial_gain)")
        H = symmetric_from_weights(w, n + m)
        H_ux, H_uu = H[n:, :n], H[n:, n:]
        if np.any(np.linalg.eigvalsh(H_uu) <= 0):
            raise NotStabilizing(f"policy evaluation {k + 1}: H_uu is not positive definite — K_{k} does not "
                                 "stabilize the plant (policy iteration needs a stabilizing lqr.initial_gain)",
                                 float(np.linalg.eigvalsh(H_uu).min()), 0.0)
        K_next = np.linalg.solve(H_uu, H_ux)
        I_K = np.vstack([np.eye(n), -K])
        P = I_K.T @ H @ I_K
        delta = float(np.linalg.norm(K_next - K))
        K, k = K_next, k + 1
        yield Iterate(k=k, delta=delta, P=P, K=K)


def q_value_iteration(measure: Measure, n: int, m: int, gamma: float = 1.0, noise: float = 0.1,
                      samples: int = 100, state_scale: float = 1.0,
                      rng: np.random.Generator | None = None) -> Iterator[Iterate]:
    """Q-function value iteration for LQR from data: action-dependent HDP (Werbos; Lewis & Vrabie 2009).

    From H_0 = 0 and K_0 = 0, each iteration fits the one-step target of the greedy Q-update by least squares,

        zᵀ H_{j+1} z = c(x, u) + γ z'ᵀ H_j z',   z = [x; u],  z' = [x'; −K_j x'],

    linear in the weights w of the quadratic basis φ(z): φ(z)ᵀ w_{j+1} = c + γ z'ᵀ H_j z'. Then
    K_{j+1} = H_uu⁻¹ H_ux of H_{j+1}. Unlike policy iteration, no stabilizing gain is needed: the target only looks
    one step ahead, and the states are drawn from Ω. With exact measurements H_{j+1} is the Riccati value
    iteration's [Q + γAᵀP_jA, γAᵀP_jB; γBᵀP_jA, R + γBᵀP_jB], P_j = H_xx − H_xu H_uu⁻¹ H_ux, learned without A
    or B. The inputs need probing noise: with σ = 0, u = −K_j x is a linear function of x and φ(z) spans too few
    directions. Iterate: P = P_{j+1}, K = K_{j+1}, delta = ||H_{j+1} − H_j||_F.

    Source: F. L. Lewis, D. Vrabie, "Reinforcement learning and adaptive dynamic programming for feedback
    control", IEEE Circuits and Systems Magazine 9(3), 2009; P. J. Werbos, "Approximate dynamic programming for
    real-time control and neural modeling", 1992.
    """
    rng = rng or np.random.default_rng(0)
    d = n + m
    H, K = np.zeros((d, d)), np.zeros((m, n))
    k = 0
    while True:
        x, u, r, x_next = explore(measure, K, samples, state_scale, noise, rng)
        z_next = np.hstack([x_next, -x_next @ K.T])
        target = -r + gamma * np.einsum("ni,ij,nj->n", z_next, H, z_next)
        phi = quadratic_features(np.hstack([x, u]))
        check_excitation(phi, f"Q-function fit {k + 1}")
        H_next = symmetric_from_weights(least_squares(phi, target, f"Q-function fit {k + 1}"), d)
        H_xx, H_ux, H_uu = H_next[:n, :n], H_next[n:, :n], H_next[n:, n:]
        if np.any(np.linalg.eigvalsh(H_uu) <= 0):
            raise Singular(f"Q-function fit {k + 1}: H_uu is not positive definite (R must be > 0)",
                           float(np.linalg.eigvalsh(H_uu).min()), 0.0)
        K = np.linalg.solve(H_uu, H_ux)
        P = H_xx - H_ux.T @ K
        delta = float(np.linalg.norm(H_next - H))
        H, k = H_next, k + 1
        yield Iterate(k=k, delta=delta, P=P, K=K.copy())


def hdp(measure: Measure, B, gamma: float = 1.0, noise: float = 0.0, samples: int = 100,
        state_scale: float = 1.0, actor_steps: int = 50, K0=None,
        rng: np.random.Generator | None = None) -> Iterator[Iterate]:
    """Heuristic dynamic programming (value iteration) with a quadratic critic and a linear actor.

    Critic: V_j(x) = xᵀP_j x = φ(x)ᵀ W_V (the n(n+1)/2 quadratic monomials, 15 for n = 5), from
    P_0 = 0. Each iteration fits the one-step target by least squares over the batch,

        φ(x_k)ᵀ W_{V,j+1} = c(x_k, u_k) + γ V_j(x_{k+1}),   u_k = −K_j x_k + σε_k,

    then the actor u = −Kx descends the gradient of c(x, u) + γ V_{j+1}(x') over the batch:

        ∂/∂u = 2Ru + 2γBᵀP_{j+1} x',   x'(u) = x'_k + B (u − u_k),   K ← K + η mean[(∂/∂u) xᵀ],

    the measured next state moved along the input matrix B (the only model knowledge used),
    with η = 1 / (2 λ_max(R + γBᵀPB) λ_max(mean xxᵀ)), `actor_steps` steps per iteration.
    R itself is read from measured costs at x = 0, where c(0, u) = uᵀRu. Probing noise is not
    needed for the critic, whose states are drawn from Ω; it only adds variance (and a bias). Iterate: P = P_{j+1}, K = K_{j+1}, delta = ||P_{j+1} − P_j||_F.

    Source: A. Al-Tamimi, F. L. Lewis, M. Abu-Khalaf, "Discrete-time nonlinear HJB solution
    using approximate dynamic programming: convergence proof", IEEE SMC-B 38(4), 2008;
    F. L. Lewis, D. Vrabie, "Reinforcement learning and adaptive dynamic programming for
    feedback control", IEEE Circuits and Systems Magazine 9(3), 2009.
    """
    B = np.atleast_2d(np.asarray(B, float))
    n, m = B.shape
    rng = rng or np.random.default_rng(0)
    K = np.zeros((m, n)) if K0 is None else np.array(K0, float).reshape(m, n)
    P = np.zeros((n, n))
    R = _input_weight(measure, n, m)
    k = 0
    while True:
        x, u, r, x_next = explore(measure, K, samples, state_scale, noise, rng)
        target = -r + gamma * np.einsum("ni,ij,nj->n", x_next, P, x_next)
        phi = quadratic_features(x)
        check_excitation(phi, f"critic fit {k + 1}")
        W = least_squares(phi, target, f"critic fit {k + 1}")
        P_next = symmetric_from_weights(W, n)
        _check_bounded(P_next, k + 1, noise, gamma)
        curvature = np.linalg.eigvalsh(R + gamma * B.T @ P_next @ B)[-1] * np.linalg.eigvalsh(x.T @ x / len(x))[-1]
        eta = 1.0 / (2 * curvature)
        with np.errstate(over="ignore", invalid="ignore"):  # a diverging critic is reported just below
            for _ in range(actor_steps):
                u_new = -x @ K.T
                x_new = x_next + (u_new - u) @ B.T
                dc_du = 2 * u_new @ R + 2 * gamma * x_new @ P_next @ B
                K = K + eta * dc_du.T @ x / len(x)
        _check_bounded(K, k + 1, noise, gamma)
        delta = float(np.linalg.norm(P_next - P))
        P, k = P_next, k + 1
        yield Iterate(k=k, delta=delta, P=P, K=K.copy())


def _check_bounded(M: np.ndarray, iteration: int, noise: float, gamma: float, limit: float = 1e10) -> None:
    if not np.all(np.isfinite(M)) or np.abs(M).max() > limit:
        raise Diverged(
            f"HDP diverged at iteration {iteration}: probing noise σ = {noise:g} adds a constant σ²(tr R + γ tr BᵀPB) to "
            f"every critic target, which a quadratic critic cannot hold; with γ = {gamma:g} it accumulates. "
            "Lower lqr.noise (HDP needs none: its states are drawn from Ω) or γ.", float(np.abs(M).max()), limit)


def _input_weight(measure: Measure, n: int, m: int) -> np.ndarray:
    """R from the measured cost at x = 0: c(0, u) = uᵀRu, read for u = e_i and e_i + e_j."""
    eye = np.eye(m)
    c_single = -measure(np.zeros((m, n)), eye)[0]
    i, j = np.triu_indices(m, 1)
    c_pair = -measure(np.zeros((len(i), n)), eye[i] + eye[j])[0] if len(i) else np.zeros(0)
    R = np.diag(c_single)
    R[i, j] = R[j, i] = (c_pair - c_single[i] - c_single[j]) / 2
    return R
