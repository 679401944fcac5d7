"""Aircraft longitudinal dynamics, discrete time (Lewis, the HDP example).

Description
-----------
Five states, two inputs, open-loop unstable. Cost Σ xᵀQx + uᵀRu with Q = I₅, R = I₂,
undiscounted. The learners may use measured (x_k, u_k, x_{k+1}) but not A.

State
-----
Five longitudinal states x₁ … x₅ (as in the source; no units given there).

Input
-----
Two control surfaces u₁, u₂.

References
----------
F. L. Lewis, D. Vrabie, V. L. Syrmos, *Optimal Control*, 3rd ed., Wiley 2012, ch. 11;
A. Al-Tamimi, F. L. Lewis, M. Abu-Khalaf, "Discrete-time nonlinear HJB solution using
approximate dynamic programming", IEEE SMC-B 38(4), 2008.
"""

from dataclasses import dataclass, field

import numpy as np

from lab.systems.linear import DiscreteLinear

A = np.array([
    [1.0722, 0.0954, 0.0, -0.0541, -0.0153],
    [4.1534, 1.1175, 0.0, -0.8000, -0.1010],
    [0.1359, 0.0071, 1.0, 0.0039, 0.0097],
    [0.0, 0.0, 0.0, 0.1353, 0.0],
    [0.0, 0.0, 0.0, 0.0, 0.1353],
])
B = np.array([
    [-0.0453, -0.0175],
    [-1.0042, -0.1131],
    [0.0075, 0.0134],
    [0.8647, 0.0],
    [0.0, 0.8647],
])


@dataclass(frozen=True, eq=False)
class Aircraft(DiscreteLinear):
    A: np.ndarray = field(default_factory=lambda: A.copy())
    B: np.ndarray = field(default_factory=lambda: B.copy())

    name = "aircraft"
    state_names = ("x1", "x2", "x3", "x4", "x5")
    input_names = ("u1", "u2")
