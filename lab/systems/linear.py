"""Discrete-time linear plants x_{t+1} = A x_t + B u_t (batched), shared by the LQR lessons' plants."""

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, eq=False)
class DiscreteLinear:
    A: np.ndarray
    B: np.ndarray
    dt: float = 1.0

    def step(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """x_{t+1} = A x_t + B u_t for rows of x (N, n) and u (N, m)."""
        return x @ self.A.T + u @ self.B.T

    def linearize(self, x0=None, u0=None) -> tuple[np.ndarray, np.ndarray]:
        """The plant is linear: (A, B) everywhere (discrete time)."""
        return self.A, self.B
