"""Fitted Q-iteration with a linear approximator, from a fixed batch of transitions.

    y_s = r_s + γ max_u' φ(x'_s)ᵀ θ_ℓ[:, u']
    θ_{ℓ+1}[:, j] = argmin_θ Σ_{s: u_s = j} (φ(x_s)ᵀ θ − y_s)² + λ ||θ||²

One regression per discrete action; the (ridge-regularized) pseudo-inverse of each
action's feature matrix is computed once, so an iteration is a few mat-vecs.
Source: Ernst, Geurts, Wehenkel, "Tree-based batch mode RL", JMLR 6, 2005;
Buşoniu et al. (2010), Alg. 3.4 (with a linear parameterization).
"""

from collections.abc import Iterator

import numpy as np
import scipy.sparse as sp

from lab.algorithms.errors import NoData
from lab.algorithms.iterate import Iterate
from lab.algorithms.problem import Problem, Transitions


def regression_operators(phi, u: np.ndarray, n_actions: int, ridge: float) -> list[np.ndarray]:
    """(Φ_jᵀΦ_j + λI)⁻¹ Φ_jᵀ for each action j, Φ_j the feature rows of the samples with u = j."""
    ops = []
    for j in range(n_actions):
        phi_j = phi[u == j]
        phi_j = phi_j.toarray() if sp.issparse(phi_j) else phi_j
        if len(phi_j) == 0:
            raise NoData(f"no samples for action {j}: increase samples", j)
        gram = phi_j.T @ phi_j + ridge * np.eye(phi_j.shape[1])
        ops.append(np.linalg.solve(gram, phi_j.T))
    return ops


def run(problem: Problem, basis, data: Transitions, ridge: float = 1e-6) -> Iterator[Iterate]:
    """Yield θ_1, θ_2, ... with delta = ||θ_{ℓ+1} − θ_ℓ||∞."""
    phi, phi_next = basis.features(data.x), basis.features(data.x_next)
    ops = regression_operators(phi, data.u, problem.n_actions, ridge)
    theta = np.zeros((basis.n_features, problem.n_actions))
    k = 0
    while True:
        y = data.r + problem.gamma * np.asarray(phi_next @ theta).max(axis=1)
        theta_next = np.stack([ops[j] @ y[data.u == j] for j in range(problem.n_actions)], axis=1)
        delta = float(np.abs(theta_next - theta).max())
        theta, k = theta_next, k + 1
        q_fit = np.asarray(phi @ theta)[np.arange(len(data)), data.u]
        yield Iterate(k=k, delta=delta, theta=theta, diagnostics={"fit_rms": rms(q_fit - y)})


def rms(e: np.ndarray) -> float:
    return float(np.sqrt(np.mean(e**2)))
