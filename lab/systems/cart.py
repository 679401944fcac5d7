"""The cart-pole's cart with its pole removed: a mass pushed along a frictionless track.

Description
-----------
m_c ẍ = F: a double integrator, sampled with the force held (exact zero-order hold):

    x_{k+1} = x_k + Ts ẋ_k + Ts² F_k / (2 m_c),    ẋ_{k+1} = ẋ_k + Ts F_k / m_c.

The plant of the PID lesson's position loop (the cascade's outer loop without the pole).

State
-----
| index | name    | unit | bounds |
|-------|---------|------|--------|
| 0     | `x`     | m    | [−2.4, 2.4] (the cart-pole's track) |
| 1     | `x_dot` | m/s  | [−3, 3] (plotting box) |

Input
-----
| index | name | unit | bounds    |
|-------|------|------|-----------|
| 0     | `F`  | N    | [−10, 10] |

Parameters
----------
m_c = 1.0 kg, Ts = 0.02 s (the cart-pole's).
"""

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from lab.systems.base import Binding, Plant
from lab.systems.linear import zero_order_hold
from lab.systems.rewards import quadratic_reward


@dataclass(frozen=True)
class Cart(Plant):
    m_c: float = 1.0
    dt: float = 0.02
    max_force: float = 10.0

    name = "cart"
    linearizable = True
    mujoco = Binding(positions=("slider",), velocities=("slider",), actuators=("force",))
    state_names = ("x", "x_dot")
    state_units = ("m", "m/s")
    input_names = ("F",)
    input_units = ("N",)
    x_low = np.array([-2.4, -3.0])
    x_high = np.array([2.4, 3.0])
    scene_scale = 0.35  # as the cart-pole's
    scene_follow = None

    @property
    def u_low(self) -> np.ndarray:
        return np.array([-self.max_force])

    @property
    def u_high(self) -> np.ndarray:
        return np.array([self.max_force])

    def linearize(self, x0=None, u0=None) -> tuple[np.ndarray, np.ndarray]:
        """Continuous-time A, B (the plant is linear)."""
        return np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [1.0 / self.m_c]])

    @cached_property
    def sampled(self) -> tuple[np.ndarray, np.ndarray]:
        """(A_d, B_d), the zero-order hold over Ts."""
        return zero_order_hold(*self.linearize(), self.dt)

    def step(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """x_{k+1} = A_d x_k + B_d F_k for rows of x and u, F clipped to ±max_force."""
        A_d, B_d = self.sampled
        return x @ A_d.T + np.clip(u, -self.max_force, self.max_force) @ B_d.T

    def reward(self, kind: str, q=(1.0, 0.1), r=0.01):
        if kind != "quadratic":
            raise ValueError(f"cart has no reward {kind!r}; allowed: {list(self.rewards)}")
        return quadratic_reward(np.diag(q), np.atleast_2d(r))
