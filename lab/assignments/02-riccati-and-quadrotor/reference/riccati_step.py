"""One step of discounted Riccati value iteration (Lancaster & Rodman 1995, ch. 13)."""

import numpy as np


def riccati_step(P, A, B, Q, R, gamma):
    BtPA = B.T @ P @ A
    return Q + gamma * A.T @ P @ A - gamma**2 * BtPA.T @ np.linalg.solve(R + gamma * B.T @ P @ B, BtPA)
