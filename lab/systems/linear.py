"""Discrete-time linear plants x_{t+1} = A x_t + B u_t (batched), shared by the LQR lessons' plants."""

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from lab.systems.base import Plant
from lab.systems.rewards import quadratic_reward


@dataclass(frozen=True, eq=False)
class DiscreteLinear(Plant):
    A: np.ndarray
    B: np.ndarray
    dt: float = 1.0

    linear = linearizable = True
    rewards = ("quadratic",)
    plot_box = 1.0  # the state box drawn in the page: |x_i| ≤ plot_box

    @property
    def x_low(self) -> np.ndarray:
        return np.full(len(self.A), -self.plot_box)

    @property
    def x_high(self) -> np.ndarray:
        return np.full(len(self.A), self.plot_box)

    def step(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """x_{t+1} = A x_t + B u_t for rows of x (N, n) and u (N, m), u clipped to the input bounds where the plant
        has them."""
        if self.u_low is not None:
            u = np.clip(u, self.u_low, self.u_high)
        return x @ self.A.T + u @ self.B.T

    def linearize(self, x0=None, u0=None) -> tuple[np.ndarray, np.ndarray]:
        """The plant is linear: (A, B) everywhere (discrete time)."""
        return self.A, self.B

    def reward(self, kind: str, q=(), r=1.0):
        """ρ(x, u) = −xᵀ diag(q) x − r uᵀu, the negative LQR stage cost."""
        if kind != "quadratic":
            raise ValueError(f"{self.name} has no reward {kind!r}; allowed: {list(self.rewards)}")
        return quadratic_reward(np.diag(q), r * np.eye(self.B.shape[1]))


def zero_order_hold(A: np.ndarray, B: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact discretization with the input held over each sample: exp([[A, B], [0, 0]] dt) = [[A_d, B_d], [0, I]]."""
    n, m = B.shape
    M = np.zeros((n + m, n + m))
    M[:n, :n], M[:n, n:] = A, B
    E = scipy.linalg.expm(M * dt)
    return E[:n, :n], E[:n, n:]
