"""Reward functions shared by several plants (RL sign: larger is better)."""

import numpy as np


def quadratic_reward(Q: np.ndarray, R: np.ndarray):
    """ρ(x, u) = −xᵀ Q x − uᵀ R u, batched over rows of x and u."""

    def rho(x: np.ndarray, u: np.ndarray, x_next: np.ndarray | None = None) -> np.ndarray:
        return -np.einsum("ni,ij,nj->n", x, Q, x) - np.einsum("ni,ij,nj->n", u, R, u)

    return rho


def quadratic_reward_one(q, r: float):
    """ρ(x, u) = −Σ_i q_i x_i² − r u² for one state and a scalar input, in plain floats (online learners)."""
    q = [float(w) for w in q]
    r = float(r)

    def rho(x, u: float) -> float:
        return -sum(w * xi * xi for w, xi in zip(q, x)) - r * u * u

    return rho
