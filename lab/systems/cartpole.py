"""Cart-pole (Barto, Sutton & Anderson; the dynamics of Gymnasium's CartPole), balanced upright.

Description
-----------
A pole hinged on a cart that a horizontal force pushes along a frictionless track. The pole
is a uniform rod of half-length l (moment of inertia m_p l²/3 about its centre), so that

    θ̈ = (g sin θ − cos θ · (F + m_p l θ̇² sin θ) / M) / (l (4/3 − m_p cos² θ / M)),
    ẍ = (F + m_p l θ̇² sin θ) / M − m_p l θ̈ cos θ / M,        M = m_c + m_p.

Integrated with one RK4 step per sample (Gymnasium uses Euler; RK4 keeps the numpy model
and MuJoCo together).

State
-----
| index | name        | unit  | bounds |
|-------|-------------|-------|--------|
| 0     | `x`         | m     | [−2.4, 2.4] (the balance task's track) |
| 1     | `theta`     | rad   | [−π, π), 0 = upright (wrapped); the task fails beyond 12° |
| 2     | `x_dot`     | m/s   | [−3, 3] (plotting box) |
| 3     | `theta_dot` | rad/s | [−4, 4] (plotting box) |

Input
-----
| index | name | unit | bounds    |
|-------|------|------|-----------|
| 0     | `F`  | N    | [−10, 10] |

Rewards
-------
`quadratic`: ρ(x, u) = −xᵀ Q x − R F², Q = diag(q) from the lesson.

Parameters
----------
m_c = 1.0 kg, m_p = 0.1 kg, l = 0.5 m (half the pole), g = 9.8 m/s², Ts = 0.02 s.

References
----------
A. G. Barto, R. S. Sutton, C. W. Anderson, "Neuronlike adaptive elements that can solve
difficult learning control problems", IEEE SMC 13(5), 1983; Gymnasium's classic_control/cartpole.py.
"""

from dataclasses import dataclass

import numpy as np

from lab.systems.base import Binding, Plant
from lab.systems.integrators import rk4, wrap_angle
from lab.systems.rewards import quadratic_reward


@dataclass(frozen=True)
class CartPole(Plant):
    m_c: float = 1.0
    m_p: float = 0.1
    l: float = 0.5
    g: float = 9.8
    dt: float = 0.02
    max_force: float = 10.0

    name = "cartpole"
    linearizable = True
    mujoco = Binding(positions=("slider", "hinge"), velocities=("slider", "hinge"), actuators=("force",), angles=("hinge",))
    state_names = ("x", "theta", "x_dot", "theta_dot")
    state_units = ("m", "rad", "m/s", "rad/s")
    input_names = ("F",)
    input_units = ("N",)
    rewards = ("quadratic",)
    upright = np.zeros(4)
    x_low = np.array([-2.4, -np.pi, -3.0, -4.0])
    x_high = np.array([2.4, np.pi, 3.0, 4.0])
    roa_axes = (1, 3)  # the region of attraction is drawn over (θ, θ̇)
    scene_scale = 0.35  # the 1-m pole drawn beside the unit-square maps
    scene_follow = "cart"  # the page keeps the cart in view (its track slides under it)

    @property
    def u_low(self) -> np.ndarray:
        return np.array([-self.max_force])

    @property
    def u_high(self) -> np.ndarray:
        return np.array([self.max_force])

    def dynamics(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Continuous-time vector field f(x, u), batched over rows."""
        _, th, x_dot, th_dot = x.T
        M = self.m_c + self.m_p
        sin, cos = np.sin(th), np.cos(th)
        temp = (u[:, 0] + self.m_p * self.l * th_dot**2 * sin) / M
        th_ddot = (self.g * sin - cos * temp) / (self.l * (4.0 / 3.0 - self.m_p * cos**2 / M))
        x_ddot = temp - self.m_p * self.l * th_ddot * cos / M
        return np.stack([x_dot, th_dot, x_ddot, th_ddot], axis=1)

    def step(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """x_{k+1}: one RK4 step of Ts with the force clipped to ±max_force, θ wrapped."""
        x_next = rk4(self.dynamics, x, np.clip(u, self.u_low, self.u_high), self.dt)
        x_next[:, 1] = wrap_angle(x_next[:, 1])
        return x_next

    def linearize(self, x0=upright, u0=(0.0,)) -> tuple[np.ndarray, np.ndarray]:
        """Continuous-time Jacobians at the upright equilibrium (θ = θ̇ = 0, F = 0)."""
        M, m, l, g = self.m_c + self.m_p, self.m_p, self.l, self.g
        d = l * (4.0 / 3.0 - m / M)
        A = np.zeros((4, 4))
        A[0, 2] = A[1, 3] = 1.0
        A[3, 1] = g / d
        A[2, 1] = -m * l * A[3, 1] / M
        B = np.zeros((4, 1))
        B[3, 0] = -1.0 / (M * d)
        B[2, 0] = 1.0 / M - m * l * B[3, 0] / M
        return A, B

    def reward(self, kind: str, q=(1.0, 10.0, 1.0, 1.0), r=0.1):
        if kind != "quadratic":
            raise ValueError(f"cartpole has no reward {kind!r}; allowed: {list(self.rewards)}")
        return quadratic_reward(np.diag(q), np.atleast_2d(r))
