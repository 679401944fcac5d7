"""Reward functions shared by several plants (RL sign: larger is better)."""

import numpy as np


def quadratic_reward(Q: np.ndarray, R: np.ndarray):
    """ρ(x, u) = −xᵀ Q x − uᵀ R u, batched over rows of x and u."""

    def rho(x: np.ndarray, u: np.ndarray, x_next: np.ndarray | None = None) -> np.ndarray:
        return -np.einsum("ni,ij,nj->n", x, Q, x) - np.einsum("ni,ij,nj->n", u, R, u)

    return rho
