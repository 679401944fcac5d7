"""Double integrator with constraints (Lawrence, the MPC section).

Description
-----------
x_{t+1} = [[1, 1], [0, 1]] x_t + [1, 0.5]ᵀ u_t; stage cost xᵀx + u²; |u| ≤ 1, |x|∞ ≤ 5.
LQR ignores the constraints, MPC respects them.

State
-----
| index | name       | bounds  |
|-------|------------|---------|
| 0     | `position` | [−5, 5] |
| 1     | `velocity` | [−5, 5] |

Input
-----
| index | name | bounds  |
|-------|------|---------|
| 0     | `u`  | [−1, 1] |

References
----------
N. P. Lawrence et al., "A reinforcement learning perspective on MPC".
"""

from dataclasses import dataclass, field

import numpy as np

from lab.systems.linear import DiscreteLinear


@dataclass(frozen=True, eq=False)
class DoubleIntegrator(DiscreteLinear):
    A: np.ndarray = field(default_factory=lambda: np.array([[1.0, 1.0], [0.0, 1.0]]))
    B: np.ndarray = field(default_factory=lambda: np.array([[1.0], [0.5]]))

    name = "double_integrator"
    state_names = ("position", "velocity")
    input_names = ("u",)
    x_low = np.array([-5.0, -5.0])
    x_high = np.array([5.0, 5.0])
    u_low = np.array([-1.0])
    u_high = np.array([1.0])
