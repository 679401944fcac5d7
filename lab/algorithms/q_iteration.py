"""Model-based Q-iteration on the centers of a basis.

    θ_{ℓ+1}[i, j] = ρ(x_i, u_j) + γ max_{j'} Σ_{i'} φ_{i'}(f(x_i, u_j)) θ_ℓ[i', j']

With the tabular basis this is classical Q-iteration, Q_{ℓ+1}(x, u) = ρ(x, u) + γ max_u' Q_ℓ(f(x, u), u');
with the interpolation basis it is fuzzy Q-iteration. Both are γ-contractions in the
∞-norm, because the next-state weights φ(f(x_i, u_j)) are non-negative and sum to 1.
The next states of all (center, action) pairs are computed once; a sweep is one sparse
mat-vec. Source: Buşoniu et al. (2010), Alg. 2.1 (Q-iteration) and Alg. 4.3 (fuzzy Q-iteration).
"""

from collections.abc import Iterator

import numpy as np
import scipy.sparse as sp

from lab.algorithms.iterate import Iterate
from lab.algorithms.plugins import pluggable
from lab.problem import Problem


def transition_model(problem: Problem, basis) -> tuple[sp.csr_matrix, np.ndarray]:
    """Φ' (m·n, n) with row j·n + i = φ(f(x_i, u_j)), and R (n, m) with R[i, j] = ρ(x_i, u_j)."""
    x = basis.centers
    n, m = len(x), problem.n_actions
    xs = np.tile(x, (m, 1))
    us = np.repeat(problem.actions, n, axis=0)
    x_next, r = problem.transition(xs, us)
    return sp.csr_matrix(basis.features(x_next)), r.reshape(m, n).T


def bellman_backup(theta: np.ndarray, phi_next: sp.csr_matrix, R: np.ndarray, gamma: float) -> np.ndarray:
    """T(θ) = R + γ Φ' max_u' θ, with θ and R of shape (n, m)."""
    return bellman_backup_t(theta.T, phi_next, R.T, gamma).T


@pluggable
def bellman_backup_t(theta_t: np.ndarray, phi_next: sp.csr_matrix, R_t: np.ndarray, gamma: float) -> np.ndarray:
    """The same on the transposed (m, n) layout the sweep uses: row j of Φ' @ V is action j's block."""
    q = (phi_next @ theta_t.max(axis=0)).reshape(R_t.shape)  # Φ' V, a fresh array: update it in place
    q *= gamma
    q += R_t
    return q


def run(problem: Problem, basis, theta0: np.ndarray | None = None) -> Iterator[Iterate]:
    """Yield θ_1, θ_2, ... with delta = ||θ_{ℓ+1} − θ_ℓ||∞. Runs until the consumer stops."""
    if basis.centers is None:
        raise ValueError("Q-iteration needs a basis with centers (tabular or interpolation)")
    phi_next, R = transition_model(problem, basis)
    theta = np.zeros_like(R) if theta0 is None else np.array(theta0, float)
    if theta.shape != R.shape:
        raise ValueError(f"theta0 has shape {theta.shape}, expected {R.shape}")
    theta_t, R_t = np.ascontiguousarray(theta.T), np.ascontiguousarray(R.T)  # (m, n): no transposes per sweep
    k = 0
    while True:
        theta_next = bellman_backup_t(theta_t, phi_next, R_t, problem.gamma)
        change = theta_next - theta_t
        delta = float(np.abs(change, out=change).max())
        theta_t, k = theta_next, k + 1
        yield Iterate(k=k, delta=delta, theta=theta_t.T)
