"""Linear-quadratic regulators and the Riccati iterations.

Control convention in this file: a COST is minimized, u = −K x,

    J = Σ_t γᵗ (x_tᵀ Q x_t + u_tᵀ R u_t),   x_{t+1} = A x_t + B u_t.

Return orders follow python-control: `(K, S, E)` = gain, Riccati solution, closed-loop eigenvalues.
"""

from collections.abc import Iterator

import numpy as np
import scipy.linalg
from pydantic import Field

from lab.algorithms.errors import NotStabilizing
from lab.algorithms.iterate import Iterate
from lab.algorithms.plugins import pluggable
from lab.common.settings import Gain, Settings


class LQRSettings(Settings):
    """The LQR family: cost Σ γᵗ (xᵀQx + uᵀRu) with Q = diag(reward.q), R = reward.r · I, u = −Kx."""

    section = "lqr"

    initial_gain: list[Gain] = Field(
        [], description="K₀ of policy iteration, row-major (inputs × states); empty = the zero gain")
    gain_scale: float = Field(1.0, ge=0, le=10, description="factor on the gain in the closed loop: u = −s K x")
    k: float | None = Field(None, ge=-10, le=10, description="a gain k of your own (one state, one input), "
                            "u = −k x, shown beside the optimal one")
    noise: float = Field(0.1, ge=0, le=100, description="exploration noise σ of the learners: u = −Kx + σ ε")
    samples_per_iter: int = Field(100, ge=1, le=100_000, description="measured transitions per learner iteration")
    state_scale: float = Field(1.0, gt=0, le=100, description="learners draw states uniformly from |x_i| ≤ this")
    actor_steps: int = Field(50, ge=1, le=10_000, description="HDP actor gradient steps per iteration")



def _check(A, B, Q, R):
    A, B, Q, R = (np.atleast_2d(np.asarray(M, float)) for M in (A, B, Q, R))
    n, m = B.shape
    if A.shape != (n, n) or Q.shape != (n, n) or R.shape != (m, m):
        raise ValueError(f"shapes do not fit: A {A.shape}, B {B.shape}, Q {Q.shape}, R {R.shape}")
    return A, B, Q, R


def lqr(A, B, Q, R):
    """Continuous-time LQR through python-control: K = R⁻¹BᵀS, AᵀS + SA − SBR⁻¹BᵀS + Q = 0."""
    import control  # imported when first needed: it takes a second, which `lab lessons` need not pay

    K, S, E = control.lqr(*_check(A, B, Q, R))
    return np.asarray(K), np.asarray(S), np.asarray(E)


def dlqr(A, B, Q, R):
    """Discrete-time LQR through python-control: K = (R + BᵀSB)⁻¹BᵀSA, S = Q + AᵀSA − AᵀSB K."""
    import control

    K, S, E = control.dlqr(*_check(A, B, Q, R))
    return np.asarray(K), np.asarray(S), np.asarray(E)


def discounted_gain(A, B, R, P, gamma: float) -> np.ndarray:
    """K = γ (R + γ BᵀPB)⁻¹ BᵀPA, the greedy gain of the discounted Bellman equation for V = xᵀPx."""
    return gamma * np.linalg.solve(R + gamma * B.T @ P @ B, B.T @ P @ A)


@pluggable
def riccati_operator(P, A, B, Q, R, gamma: float) -> np.ndarray:
    """R(P) = Q + γAᵀPA − γ²AᵀPB (R + γBᵀPB)⁻¹ BᵀPA."""
    return Q + gamma * A.T @ P @ A - gamma**2 * A.T @ P @ B @ np.linalg.solve(R + gamma * B.T @ P @ B, B.T @ P @ A)


def discounted_dlqr(A, B, Q, R, gamma: float):
    """Discounted discrete LQR: the fixed point P = R(P) of `riccati_operator` and its gain.

    .. math:: P = Q + \\gamma A^\\top P A - \\gamma^2 A^\\top P B (R + \\gamma B^\\top P B)^{-1} B^\\top P A,
              \\quad K = \\gamma (R + \\gamma B^\\top P B)^{-1} B^\\top P A

    The discounted problem is the undiscounted one for (√γA, √γB): both must be scaled, and
    then the solver's P is right and its gain (R + γBᵀPB)⁻¹ γBᵀPA equals K. Scaling only A
    (the shortcut often seen) solves a different Riccati equation, whose gain is not
    the discounted-optimal one. Either way, stability of the plant is a property of
    A − BK, not of √γ(A − BK): a small γ can make the "optimal" K leave A − BK unstable.
    Returns (K, P, E) with E the eigenvalues of A − BK.
    """
    A, B, Q, R = _check(A, B, Q, R)
    if not 0 < gamma <= 1:
        raise ValueError(f"gamma must be in (0, 1], got {gamma}")
    s = np.sqrt(gamma)
    P = scipy.linalg.solve_discrete_are(s * A, s * B, Q, R)
    K = discounted_gain(A, B, R, P, gamma)
    return K, P, np.linalg.eigvals(A - B @ K)


def evaluate_gain(A, B, Q, R, K, gamma: float = 1.0) -> np.ndarray | None:
    """P_K of u = −Kx: P = Q + KᵀRK + γ (A − BK)ᵀ P (A − BK) (a Lyapunov solve); None if √γ(A − BK) is not stable."""
    Acl = np.sqrt(gamma) * (A - B @ K)
    if max(abs(np.linalg.eigvals(Acl))) >= 1:
        return None
    return scipy.linalg.solve_discrete_lyapunov(Acl.T, Q + K.T @ R @ K)


def value_iteration(A, B, Q, R, gamma: float = 1.0, P0=None) -> Iterator[Iterate]:
    """Riccati value iteration (Lancaster & Rodman): P_{j+1} = R(P_j) from P_0 = 0, K_j its greedy gain.

    No stabilizing start is needed. delta = ||P_{j+1} − P_j||_F; diagnostics["error"] = ||P_j − P*||_F.
    Source: P. Lancaster, L. Rodman, *Algebraic Riccati Equations*, Oxford 1995, ch. 13.
    """
    A, B, Q, R = _check(A, B, Q, R)
    _, P_star, _ = discounted_dlqr(A, B, Q, R, gamma)
    P = np.zeros_like(Q) if P0 is None else np.asarray(P0, float)
    k = 0
    while True:
        P_next = riccati_operator(P, A, B, Q, R, gamma)
        delta = float(np.linalg.norm(P_next - P))
        P, k = P_next, k + 1
        yield Iterate(k=k, delta=delta, P=P, K=discounted_gain(A, B, R, P, gamma),
                      diagnostics={"error": float(np.linalg.norm(P - P_star))})


def policy_iteration(A, B, Q, R, K0, gamma: float = 1.0) -> Iterator[Iterate]:
    """Riccati policy iteration (Hewer): evaluate K_j by a Lyapunov solve, then improve it.

        P_j = Q + K_jᵀRK_j + γ (A − BK_j)ᵀ P_j (A − BK_j),   K_{j+1} = γ (R + γBᵀP_jB)⁻¹ BᵀP_jA

    Needs a stabilizing K_0 (spectral radius of √γ(A − BK_0) below 1); each K_j then stays
    stabilizing and P_j decreases monotonically to P*. Source: G. Hewer, "An iterative
    technique for the computation of the steady state gains for the discrete optimal
    regulator", IEEE TAC 16(4), 1971.
    """
    A, B, Q, R = _check(A, B, Q, R)
    K = np.atleast_2d(np.asarray(K0, float))
    rho = max(abs(np.linalg.eigvals(np.sqrt(gamma) * (A - B @ K))))
    if rho >= 1:
        raise NotStabilizing(f"policy iteration needs a stabilizing K0: the spectral radius of √γ(A − B K0) is "
                             f"{rho:.4g} ≥ 1", float(rho), 1.0)
    _, P_star, _ = discounted_dlqr(A, B, Q, R, gamma)
    P = None
    k = 0
    while True:
        P_next = evaluate_gain(A, B, Q, R, K, gamma)
        delta = float(np.inf if P is None else np.linalg.norm(P_next - P))
        P, k = P_next, k + 1
        K = discounted_gain(A, B, R, P, gamma)
        yield Iterate(k=k, delta=delta, P=P, K=K, diagnostics={"error": float(np.linalg.norm(P - P_star))})
