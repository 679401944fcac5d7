"""Reward functions shared by several plants (RL sign: larger is better)."""

import numpy as np


def quadratic_reward(Q: np.ndarray, R: np.ndarray, u_ref: np.ndarray | None = None):
    """ρ(x, u) = −xᵀ Q x − (u − u_ref)ᵀ R (u − u_ref), batched over rows of x and u (u_ref: e.g. a hover thrust)."""
    u_eq = np.zeros(R.shape[0]) if u_ref is None else np.asarray(u_ref, float)

    def rho(x: np.ndarray, u: np.ndarray, x_next: np.ndarray | None = None) -> np.ndarray:
        du = u - u_eq
        return -np.einsum("ni,ij,nj->n", x, Q, x) - np.einsum("ni,ij,nj->n", du, R, du)

    return rho


def quadratic_reward_one(q, r: float):
    """ρ(x, u) = −Σ_i q_i x_i² − r u² for one state and a scalar input, in plain floats (online learners)."""
    q = [float(w) for w in q]
    r = float(r)

    def rho(x, u: float) -> float:
        return -sum(w * xi * xi for w, xi in zip(q, x)) - r * u * u

    return rho
