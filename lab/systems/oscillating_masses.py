"""Two oscillating masses, discrete time (do-mpc's example "oscillating_masses_discrete").

Description
-----------
Two masses on a line, wall – spring – mass 1 – spring – mass 2 – spring – wall, a force input on mass 2,
sampled every Ts = 0.5 s: x_{t+1} = A x_t + B u_t with do-mpc's matrices, |u| ≤ 0.5.

A is the exact discretization of the chain with m = 1 kg and k = 1 N/m (exp(A_c Ts) matches do-mpc's three
digits to 4.2e-4). do-mpc's B is not the zero-order hold of a force on mass 2 alone (that gives
[0.003, 0.020, 0.120, 0.460]ᵀ); its input also enters mass 2's position. `model(stiffness, mass)` keeps the
input direction that reproduces B, B_c = (∫₀^Ts e^{A_c s} ds)⁻¹ B, and scales it by 1/m: at (1, 1) it gives
(exp(A_c Ts), B), and other parameters give the perturbed ("bad") models an MPC designer might identify.

State
-----
| index | name         | bounds (do-mpc's) |
|-------|--------------|-------------------|
| 0     | `position_1` | [−4, 4] m         |
| 1     | `velocity_1` | [−10, 10] m/s     |
| 2     | `position_2` | [−4, 4] m         |
| 3     | `velocity_2` | [−10, 10] m/s     |

Input
-----
| index | name    | bounds      |
|-------|---------|-------------|
| 0     | `force` | [−0.5, 0.5] |

References
----------
S. Lucia, A. Tatulea-Codrean, C. Schoppmeyer, S. Engell, "Rapid development of modular and sustainable nonlinear
model predictive control solutions", Control Engineering Practice 60, 2017 (do-mpc), examples/
oscillating_masses_discrete/template_model.py.
"""

from dataclasses import dataclass, field

import numpy as np

from lab.systems.base import Binding
from lab.systems.linear import DiscreteLinear, zero_order_hold

A = np.array([
    [0.763, 0.460, 0.115, 0.020],
    [-0.899, 0.763, 0.420, 0.115],
    [0.115, 0.020, 0.763, 0.460],
    [0.420, 0.115, -0.899, 0.763],
])
B = np.array([[0.014], [0.063], [0.221], [0.367]])
TS = 0.5


def chain(stiffness: float, mass: float) -> np.ndarray:
    """A_c of wall – k – m – k – m – k – wall, state (p₁, v₁, p₂, v₂)."""
    w = stiffness / mass
    return np.array([[0, 1, 0, 0], [-2 * w, 0, w, 0], [0, 0, 0, 1], [w, 0, -2 * w, 0]], float)


@dataclass(frozen=True, eq=False)
class OscillatingMasses(DiscreteLinear):
    A: np.ndarray = field(default_factory=lambda: A.copy())
    B: np.ndarray = field(default_factory=lambda: B.copy())
    dt: float = TS

    name = "oscillating_masses"
    state_names = ("position_1", "velocity_1", "position_2", "velocity_2")
    input_names = ("force",)
    state_units = ("m", "m/s", "m", "m/s")
    input_units = ("N",)
    x_low = np.array([-4.0, -10.0, -4.0, -10.0])
    x_high = np.array([4.0, 10.0, 4.0, 10.0])
    u_low = np.array([-0.5])
    u_high = np.array([0.5])
    roa_axes = (0, 2)  # the maps show the two positions
    mujoco = Binding(positions=("slide_1", "slide_2"), velocities=("slide_1", "slide_2"), actuators=("force",),
                      order=(0, 2, 1, 3))
    mujoco_steps = False  # do-mpc's B is no force on the MJCF's chain: the scene shows the numpy model's states
    scene_scale = 0.2  # the 6-m track drawn 1.2 wide, beside the unit-square maps

    def model(self, stiffness: float = 1.0, mass: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
        """(Â, B̂) of the chain with springs of `stiffness` × 1 N/m and masses of `mass` × 1 kg, with do-mpc's
        input direction B_c (see the module's docstring); (1, 1) gives (exp(A_c Ts), B)."""
        _, G = zero_order_hold(chain(1.0, 1.0), np.eye(4), TS)
        input_direction = np.linalg.solve(G, B)
        A_hat, G_hat = zero_order_hold(chain(stiffness, mass), np.eye(4), TS)
        return A_hat, G_hat @ input_direction / mass
