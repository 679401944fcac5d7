"""One step of discounted Riccati value iteration (Lancaster & Rodman 1995, ch. 13)."""

import numpy as np


def riccati_step(P, A, B, Q, R, gamma):
    gain = np.linalg.solve(R + gamma * B.T @ P @ B, B.T @ P @ A)  # (R + γBᵀPB)⁻¹ BᵀPA
    P_next = Q + gamma * A.T @ P @ A - gamma**2 * A.T @ P @ B @ gain
    return (P_next + P_next.T) / 2  # symmetric to the last bit: rounding must not grow along an unstable A
