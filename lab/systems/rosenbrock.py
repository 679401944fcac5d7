"""Rosenbrock "banana" function: the target of the function-approximation lesson.

Description
-----------
Not a plant: a static function of two variables with a curved, narrow valley,
hard for coarse approximators.

    f(x) = (1 − x₁)² + 100 [(x₂ + 1.5) − x₁²]²

State
-----
| index | name | bounds  |
|-------|------|---------|
| 0     | `x1` | [−2, 2] |
| 1     | `x2` | [−1, 3] |

References
----------
L. Buşoniu, lecture notes on approximate RL, Part II (function approximation).
The notes state neither the domain nor the RBFs' width. On this domain, with plain Gaussian RBFs as wide as
the centre spacing, the median validation error over 20 random training draws is within about 5 % of the
notes' (5399 for RBFs, 4175 for interpolation) and in their order (tests/test_sources.py).
"""

from dataclasses import dataclass

import numpy as np

from lab.systems.base import TargetFunction


@dataclass(frozen=True)
class Rosenbrock(TargetFunction):
    name = "rosenbrock"
    state_names = ("x1", "x2")
    state_units = ("", "")
    rewards = ()
    x_low = np.array([-2.0, -1.0])
    x_high = np.array([2.0, 3.0])

    def __call__(self, x: np.ndarray) -> np.ndarray:
        x1, x2 = x.T
        return (1 - x1) ** 2 + 100 * ((x2 + 1.5) - x1**2) ** 2

    def validation_grid(self, n: int = 31) -> np.ndarray:
        axes = [np.linspace(lo, hi, n) for lo, hi in zip(self.x_low, self.x_high)]
        return np.stack([g.ravel() for g in np.meshgrid(*axes, indexing="ij")], axis=1)
