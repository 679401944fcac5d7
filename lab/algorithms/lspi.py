"""Least-squares policy iteration (LSPI): LSTD-Q evaluation + greedy improvement.

State-action features are the state features in the block of the action,
φ(x, u_j) = e_j ⊗ φ(x). With h_k the greedy policy of θ_k, LSTD-Q solves

    A θ = b,  A = Σ_s φ(x_s, u_s) [φ(x_s, u_s) − γ φ(x'_s, h_k(x'_s))]ᵀ,  b = Σ_s φ(x_s, u_s) r_s

and h_{k+1}(x) = argmax_u φ(x, u)ᵀ θ_{k+1}. The block structure makes A a sum of m²
small products F_jᵀ F'_{jj'} over the samples with u = j and h(x') = j' (no loop over samples).
Source: Lagoudakis & Parr, "Least-squares policy iteration", JMLR 4, 2003;
Buşoniu et al. (2010), Alg. 5.1 and the inverted-pendulum example of Sec. 5.6.
"""

from collections.abc import Iterator

import numpy as np
import scipy.sparse as sp

from lab.algorithms.iterate import Iterate
from lab.algorithms.problem import Problem, Transitions
from lab.approximators import greedy


def dense(phi) -> np.ndarray:
    return phi.toarray() if sp.issparse(phi) else np.asarray(phi)


def lstd_q(F, F_next, u, h_next, r, gamma: float, m: int) -> np.ndarray:
    """Solve the LSTD-Q equations for the policy whose actions at x'_s are h_next; θ is (n, m)."""
    n = F.shape[1]
    A = np.zeros((m * n, m * n))
    b = np.zeros(m * n)
    for j in range(m):
        rows = u == j
        Fj = F[rows]
        A[j * n : (j + 1) * n, j * n : (j + 1) * n] += Fj.T @ Fj
        b[j * n : (j + 1) * n] = Fj.T @ r[rows]
        for jn in range(m):
            both = rows & (h_next == jn)
            A[j * n : (j + 1) * n, jn * n : (jn + 1) * n] -= gamma * F[both].T @ F_next[both]
    try:
        w = np.linalg.solve(A, b)
    except np.linalg.LinAlgError:
        w = np.linalg.lstsq(A, b, rcond=None)[0]
    return w.reshape(m, n).T


def run(problem: Problem, basis, data: Transitions) -> Iterator[Iterate]:
    """Yield θ_1, θ_2, ... with delta = ||θ_{k+1} − θ_k||∞ and the number of greedy actions changed."""
    F, F_next = dense(basis.features(data.x)), dense(basis.features(data.x_next))
    theta = np.zeros((basis.n_features, problem.n_actions))
    h_next = greedy(F_next @ theta)
    k = 0
    while True:
        theta_next = lstd_q(F, F_next, data.u, h_next, data.r, problem.gamma, problem.n_actions)
        h_new = greedy(F_next @ theta_next)
        delta = float(np.abs(theta_next - theta).max())
        changed = int(np.count_nonzero(h_new != h_next))
        theta, h_next, k = theta_next, h_new, k + 1
        yield Iterate(k=k, delta=delta, theta=theta, diagnostics={"policy_changes": changed})
