"""Planar quadrotor (Crazyflie 2 class) in the x-z plane: two rotors, hover and go-to-setpoint.

Description
-----------
A rigid body of mass m and pitch inertia I with two rotors at ±arm along its body x axis, each
pushing along the body z axis. With the pitch φ (rotation about +y, positive tilts the thrust
towards +x) and the thrusts T₁ (rotor at −arm) and T₂ (rotor at +arm):

    ẍ = (T₁ + T₂) sin φ / m,   z̈ = (T₁ + T₂) cos φ / m − g,   φ̈ = arm (T₁ − T₂) / I.

Hover: φ = 0, T₁ = T₂ = m g / 2. One RK4 step per sample of 10 ms.

State
-----
| index | name      | unit  | bounds |
|-------|-----------|-------|--------|
| 0     | `x`       | m     | [−1, 1] (plotting box) |
| 1     | `z`       | m     | [−1, 1] (plotting box; 0 = the hover height) |
| 2     | `phi`     | rad   | [−π, π) (wrapped) |
| 3     | `x_dot`   | m/s   | [−2, 2] |
| 4     | `z_dot`   | m/s   | [−2, 2] |
| 5     | `phi_dot` | rad/s | [−10, 10] |

Input
-----
| index | name | unit | bounds      |
|-------|------|------|-------------|
| 0     | `T1` | N    | [0, 0.15]   |
| 1     | `T2` | N    | [0, 0.15]   |

Rewards
-------
`quadratic`: ρ = −(x − x_eq)ᵀ Q (x − x_eq) − r ‖u − u_eq‖², deviations from hover.

Parameters
----------
m = 0.027 kg, I = 2.3951·10⁻⁵ kg m² (the Crazyflie's x-axis inertia), arm = 0.046 m,
g = 9.81 m/s², each rotor 0 to 0.15 N, Ts = 0.01 s.

References
----------
The Crazyflie 2 parameters of problems.md; the planar model as in R. Tedrake, *Underactuated
Robotics*, ch. 3 (the planar quadrotor).
"""

from dataclasses import dataclass

import numpy as np

from lab.systems.base import Binding, Plant
from lab.systems.integrators import rk4, wrap_angle
from lab.systems.rewards import quadratic_reward


@dataclass(frozen=True)
class PlanarQuadrotor(Plant):
    m: float = 0.027
    I: float = 2.3951e-5
    arm: float = 0.046
    g: float = 9.81
    dt: float = 0.01
    max_thrust: float = 0.15

    name = "planar_quadrotor"
    linearizable = True
    mujoco = Binding(positions=("x", "z", "pitch"), velocities=("x", "z", "pitch"), actuators=("T1", "T2"), angles=("pitch",))
    state_names = ("x", "z", "phi", "x_dot", "z_dot", "phi_dot")
    state_units = ("m", "m", "rad", "m/s", "m/s", "rad/s")
    input_names = ("T1", "T2")
    input_units = ("N", "N")
    rewards = ("quadratic",)
    upright = np.zeros(6)
    x_low = np.array([-1.0, -1.0, -np.pi, -2.0, -2.0, -10.0])
    x_high = np.array([1.0, 1.0, np.pi, 2.0, 2.0, 10.0])
    roa_axes = (0, 2)
    scene_scale = 5.0

    @property
    def u_low(self) -> np.ndarray:
        return np.zeros(2)

    @property
    def u_high(self) -> np.ndarray:
        return np.full(2, self.max_thrust)

    @property
    def u_eq(self) -> np.ndarray:
        return np.full(2, self.m * self.g / 2)

    def dynamics(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Continuous-time vector field f(x, u), batched over rows."""
        _, _, phi, x_dot, z_dot, phi_dot = x.T
        T1, T2 = u.T
        thrust = T1 + T2
        return np.stack([x_dot, z_dot, phi_dot, thrust * np.sin(phi) / self.m, thrust * np.cos(phi) / self.m - self.g,
                         self.arm * (T1 - T2) / self.I], axis=1)

    def step(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        x_next = rk4(self.dynamics, x, np.clip(u, self.u_low, self.u_high), self.dt)
        x_next[:, 2] = wrap_angle(x_next[:, 2])
        return x_next

    def linearize(self, x0=upright, u0=None) -> tuple[np.ndarray, np.ndarray]:
        """Continuous-time Jacobians at hover (φ = 0, T₁ = T₂ = m g / 2)."""
        A = np.zeros((6, 6))
        A[0, 3] = A[1, 4] = A[2, 5] = 1.0
        A[3, 2] = self.g  # (T₁ + T₂) cos φ / m at hover
        B = np.zeros((6, 2))
        B[4] = 1.0 / self.m
        B[5] = [self.arm / self.I, -self.arm / self.I]
        return A, B

    def reward(self, kind: str, q=(1.0,) * 6, r=1.0):
        if kind != "quadratic":
            raise ValueError(f"planar_quadrotor has no reward {kind!r}; allowed: {list(self.rewards)}")
        return quadratic_reward(np.diag(q), r * np.eye(len(self.input_names)), self.u_eq)
