"""Fuzzy Q-iteration's sweeps compiled with numba: many sweeps per call, the weights' columns from the grid.

Each sweep is the readable one, `q_iteration.bellman_backup_t` with Φ' stored as a CSR matrix,

    V = max_j θ[j],    θ'[j, i] = R[j, i] + γ Σ_c φ_c(f(x_i, u_j)) V[b_{ij} + o_c],

where b_{ij} is the flat index of the lower corner of the cell holding f(x_i, u_j) and o_c are the 2^d corners'
offsets from it, in the CSR row's order. The products, the sum over the corners (in order, from 0) and the
γ-scaling are the readable sweep's floating-point operations one for one, so θ agrees bit for bit
(tests/test_compiled_dp.py). Only the storage differs: a row keeps b and its 2^d weights (40 bytes on a 2-D grid
against the CSR's 56), the columns follow from the grid's strides. (Recomputing the weights from the fractions
each sweep reads less but multiplies more: 20 % slower here, where a sweep is bound by the multiplier ports.)

A call runs up to `out.shape[0]` sweeps and stops early after the first whose change is ≤ tol, so that a run
pays one Python call per block of sweeps, not per sweep.
"""

import numpy as np
from numba import njit


@njit(cache=True, boundscheck=False)
def greedy_values(theta: np.ndarray, V: np.ndarray) -> None:
    """V[i] = max_j θ[j, i] over the actions (the rows of the (m, n) layout)."""
    m, n = theta.shape
    for i in range(n):
        V[i] = theta[0, i]
    for j in range(1, m):
        for i in range(n):
            if theta[j, i] > V[i]:
                V[i] = theta[j, i]


@njit(cache=True, boundscheck=False)
def backup_bilinear(V, base, W, stride, R, gamma, prev, new) -> float:
    """One sweep on a 2-D grid into `new` (flat, (m·n,)); returns ||new − prev||∞. The corners' offsets are
    0, 1, stride, stride + 1: unrolled, the sweep runs ~20 % faster than the loop of `backup_multilinear`."""
    delta = 0.0
    for r in range(base.size):
        b = base[r]
        q = W[r, 0] * V[b]
        q += W[r, 1] * V[b + 1]
        q += W[r, 2] * V[b + stride]
        q += W[r, 3] * V[b + stride + 1]
        q = q * gamma + R[r]
        new[r] = q
        change = abs(q - prev[r])
        if change > delta:
            delta = change
    return delta


@njit(cache=True, boundscheck=False)
def backup_multilinear(V, base, W, offsets, R, gamma, prev, new) -> float:
    """One sweep on a grid of any dimension. Four rows at a time, each summed over its corners in order: four
    independent chains of additions instead of one (~17 % faster on the acrobot's 16 corners)."""
    rows = base.size
    delta = 0.0
    r = 0
    while r + 4 <= rows:
        b0, b1, b2, b3 = base[r], base[r + 1], base[r + 2], base[r + 3]
        q0 = q1 = q2 = q3 = 0.0
        for c in range(offsets.size):
            o = offsets[c]
            q0 += W[r, c] * V[b0 + o]
            q1 += W[r + 1, c] * V[b1 + o]
            q2 += W[r + 2, c] * V[b2 + o]
            q3 += W[r + 3, c] * V[b3 + o]
        q0, q1, q2, q3 = q0 * gamma + R[r], q1 * gamma + R[r + 1], q2 * gamma + R[r + 2], q3 * gamma + R[r + 3]
        new[r], new[r + 1], new[r + 2], new[r + 3] = q0, q1, q2, q3
        delta = max(delta, abs(q0 - prev[r]), abs(q1 - prev[r + 1]), abs(q2 - prev[r + 2]), abs(q3 - prev[r + 3]))
        r += 4
    for r in range(r, rows):
        q = 0.0
        for c in range(offsets.size):
            q += W[r, c] * V[base[r] + offsets[c]]
        q = q * gamma + R[r]
        new[r] = q
        delta = max(delta, abs(q - prev[r]))
    return delta


@njit(cache=True, boundscheck=False)
def sweeps(theta, base, W, offsets, R, gamma, tol, out, deltas) -> int:
    """Sweeps from θ (m, n) into out[0], out[1], ...; deltas[k] = ||out[k] − out[k−1]||∞; returns how many ran."""
    K, m, n = out.shape
    V = np.empty(n)
    prev = theta
    for k in range(K):
        greedy_values(prev, V)
        new = out[k].reshape(m * n)
        if offsets.size == 4:  # a 2-D grid: the offsets are 0, 1, stride, stride + 1
            deltas[k] = backup_bilinear(V, base, W, offsets[2], R.reshape(m * n), gamma, prev.reshape(m * n), new)
        else:
            deltas[k] = backup_multilinear(V, base, W, offsets, R.reshape(m * n), gamma, prev.reshape(m * n), new)
        prev = out[k]
        if deltas[k] <= tol:
            return k + 1
    return K
