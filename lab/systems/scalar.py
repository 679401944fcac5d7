"""Scalar linear system of the discount-factor lesson.

Description
-----------
x_{t+1} = a x_t + b u_t with a = 1.1 (open-loop unstable), b = 0.5; cost Σ γᵗ (x² + u²).
For a fixed gain, u = −k x, the cost from x₀ = 1 has the closed form (q = r = 1)
J(k) = (1 + k²) / (1 − γ (a − b k)²) where γ (a − b k)² < 1, infinite otherwise.

State
-----
| index | name | unit | bounds |
|-------|------|------|--------|
| 0     | `x`  | –    | unbounded |

Input
-----
| index | name | unit | bounds |
|-------|------|------|--------|
| 0     | `u`  | –    | unbounded |

Parameters
----------
a = 1.1, b = 0.5.

References
----------
N. P. Lawrence et al., "A reinforcement learning perspective on MPC" (the scalar example).
"""

from dataclasses import dataclass, field

import numpy as np

from lab.systems.linear import DiscreteLinear


@dataclass(frozen=True, eq=False)
class Scalar(DiscreteLinear):
    a: float = 1.1
    b: float = 0.5
    A: np.ndarray = field(init=False)
    B: np.ndarray = field(init=False)

    plot_box = 2.0
    name = "scalar"
    state_names = ("x",)
    input_names = ("u",)

    def __post_init__(self):
        object.__setattr__(self, "A", np.array([[self.a]]))
        object.__setattr__(self, "B", np.array([[self.b]]))

    def cost_of_gain(self, k, gamma: float, x0: float = 1.0, q: float = 1.0, r: float = 1.0):
        """J(k) = x₀² (q + r k²) / (1 − γ (a − b k)²), np.inf where the discounted closed loop diverges."""
        k = np.asarray(k, float)
        growth = gamma * (self.a - self.b * k) ** 2
        with np.errstate(divide="ignore"):
            return np.where(growth < 1, x0**2 * (q + r * k**2) / (1 - growth), np.inf)

    def stabilizing_discount(self, q: float = 1.0, r: float = 1.0) -> float | None:
        """The γ below which the discounted-optimal gain k*(γ) no longer stabilizes the plant (None if a stable plant).

        k* = γabP / (r + γb²P) makes a − bk* = a r / (r + b²s) with s = γP; the loop is on the edge, |a − bk*| = 1,
        at s = r(|a| − 1) / b², where the discounted Riccati equation P = q + γa²P − (γabP)² / (r + γb²P) gives
        P = q + a²s − |a| b² s² / r, so γ = s / P (5/18 for a = 1.1, b = 0.5, q = r = 1)."""
        a, b = abs(self.a), self.b
        if a < 1:
            return None
        s = r * (a - 1) / b**2
        return s / (q + a**2 * s - a * b**2 * s**2 / r)
