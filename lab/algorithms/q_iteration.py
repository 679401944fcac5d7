"""Model-based Q-iteration on the centers of a basis.

    θ_{ℓ+1}[i, j] = ρ(x_i, u_j) + γ max_{j'} Σ_{i'} φ_{i'}(f(x_i, u_j)) θ_ℓ[i', j']

With the tabular basis this is classical Q-iteration, Q_{ℓ+1}(x, u) = ρ(x, u) + γ max_u' Q_ℓ(f(x, u), u');
with the interpolation basis it is fuzzy Q-iteration. Both are γ-contractions in the
∞-norm, because the next-state weights φ(f(x_i, u_j)) are non-negative and sum to 1.
The next states of all (center, action) pairs are computed once; a sweep is one sparse
mat-vec (`bellman_backup_t`, the readable sweep the lessons quote). With the interpolation basis the
same sweeps run compiled, many per call, reading the weights from the grid's structure instead of
Φ' (lab/compiled/dp.py): the same θ bit for bit. Source: Buşoniu et al. (2010), Alg. 2.1
(Q-iteration) and Alg. 4.3 (fuzzy Q-iteration).
"""

from collections.abc import Callable, Iterator

import numpy as np
import scipy.sparse as sp

from lab.algorithms.iterate import Iterate
from lab.algorithms.plugins import is_replaced, pluggable
from lab.algorithms.problem import Problem
from lab.compiled import pays

# A compiled call runs sweeps into one fresh block of at most this many bytes of iterates (or one sweep): small
# enough for the allocator to reuse freed blocks (a new block of pages costs as much as the sweeps), and the
# page's pacing still sees every iterate.
BLOCK_BYTES = 128 << 10
SAVED_S_PER_ROW = 6e-9


def next_states(problem: Problem, basis) -> tuple[np.ndarray, np.ndarray]:
    """f(x_i, u_j) (m·n, d) in row j·n + i, and R (n, m) with R[i, j] = ρ(x_i, u_j)."""
    x = basis.centers
    n, m = len(x), problem.n_actions
    x_next, r = problem.transition(np.tile(x, (m, 1)), np.repeat(problem.actions, n, axis=0))
    return x_next, r.reshape(m, n).T


def transition_model(problem: Problem, basis) -> tuple[sp.csr_matrix, np.ndarray]:
    """Φ' (m·n, n) with row j·n + i = φ(f(x_i, u_j)), and R (n, m) with R[i, j] = ρ(x_i, u_j)."""
    x_next, R = next_states(problem, basis)
    return sp.csr_matrix(basis.features(x_next)), R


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


def run(problem: Problem, basis, theta0: np.ndarray | None = None, tol: float = 0.0,
        compiled: bool | None = None) -> Iterator[Iterate]:
    """Yield θ_1, θ_2, ... with delta = ||θ_{ℓ+1} − θ_ℓ||∞. Runs until the consumer stops.

    tol: the consumer's stopping change, if it has one: compiled sweeps never run ahead past the first iterate
    with delta ≤ tol (the iterates are the same whatever it is). compiled: True runs the compiled sweeps on an
    interpolation basis, False the readable ones, None (the default) the compiled ones where they pay for numba's
    start-up (`lab.compiled.pays`). A student's plugged-in `bellman_backup` always runs in the readable loop."""
    if basis.centers is None:
        raise ValueError("Q-iteration needs a basis with centers (tabular or interpolation)")
    n, m = len(basis.centers), problem.n_actions
    theta = np.zeros((n, m)) if theta0 is None else np.array(theta0, float)
    if theta.shape != (n, m):
        raise ValueError(f"theta0 has shape {theta.shape}, expected {(n, m)}")
    theta_t = np.ascontiguousarray(theta.T)  # (m, n): no transposes per sweep
    x_next, R = next_states(problem, basis)
    R_t = np.ascontiguousarray(R.T)
    if compiled is None:
        compiled = pays(compiled_saving_s(R_t, theta_t, problem.gamma, tol, basis))
    if compiled and basis.kind == "interpolation" and not is_replaced(bellman_backup_t):
        structure = grid_structure(basis, x_next)
        del x_next
        yield from compiled_sweeps(theta_t, structure, R_t, problem.gamma, tol)
        return
    phi_next = sp.csr_matrix(basis.features(x_next))
    del x_next
    k = 0
    while True:
        theta_next = bellman_backup_t(theta_t, phi_next, R_t, problem.gamma)
        change = theta_next - theta_t
        delta = float(np.abs(change, out=change).max())
        theta_t, k = theta_next, k + 1
        yield Iterate(k=k, delta=delta, theta=theta_t.T)


def sweeps_bound(R_t: np.ndarray, theta_t: np.ndarray, gamma: float, tol: float) -> float:
    """At most how many sweeps reach a change ≤ tol: δ_k ≤ γ^{k−1} δ_1 with δ_1 ≤ ||R||∞ + (1 + γ)||θ_0||∞."""
    if tol <= 0:
        return np.inf
    delta_1 = np.abs(R_t).max() + (1 + gamma) * np.abs(theta_t).max()
    return 1 + max(0.0, np.log(tol / delta_1) / np.log(gamma)) if delta_1 > tol else 1


def compiled_saving_s(R_t: np.ndarray, theta_t: np.ndarray, gamma: float, tol: float, basis) -> float:
    """Seconds the compiled sweeps save over the readable ones (benchmarks/dp.py: 9 against 3 ns a row on a 2-D grid;
    on grids of more dimensions the two move the same weights at about the same pace)."""
    bilinear = basis.kind == "interpolation" and len(basis.grid.shape) == 2
    return (SAVED_S_PER_ROW if bilinear else 0.0) * R_t.size * sweeps_bound(R_t, theta_t, gamma, tol)


def grid_structure(basis, x_next: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Φ' as the compiled sweeps read it: each row's cell (its lower corner's flat index b), the 2^d weights W of
    the cell's corners and the corners' offsets from b (the columns are b + offsets)."""
    base, t = basis.cells(x_next)
    return base, basis.corner_weights(t), basis.corner_offsets


def compiled_sweeps(theta_t: np.ndarray, structure: tuple, R_t: np.ndarray, gamma: float,
                    tol: float) -> Iterator[Iterate]:
    """`run`'s sweeps on an interpolation basis, a block of sweeps per compiled call."""
    from lab.compiled import call, dp

    sweeps: Callable[..., int] = dp.sweeps
    size, k = max(1, BLOCK_BYTES // R_t.nbytes), 0
    while True:
        block, deltas = np.empty((size, *R_t.shape)), np.empty(size)
        done = call(sweeps, theta_t, *structure, R_t, gamma, tol, block, deltas)
        for theta_next, delta in zip(block[:done], deltas[:done].tolist()):
            k += 1
            yield Iterate(k=k, delta=delta, theta=theta_next.T)
        theta_t = block[done - 1]
