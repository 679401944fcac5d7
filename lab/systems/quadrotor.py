"""Quadrotor (Crazyflie 2 class), 3-D rigid body with four rotor thrusts, in ZYX Euler angles.

Description
-----------
Position p = (x, y, z), attitude η = (ψ, θ, φ) (yaw, pitch, roll; R = R_z(ψ) R_y(θ) R_x(φ)),
and their rates. Four rotors in "+" layout at arm length a on the body axes (rotor 1 on +x,
2 on +y, 3 on −x, 4 on −y), each a thrust T_i along the body z axis and a yaw torque ±c T_i
(rotors 1 and 3 counter-clockwise, 2 and 4 clockwise):

    m p̈ = R e₃ ΣT_i − m g e₃,      J ω̇ + ω × J ω = τ = (a (T₂ − T₄), a (T₃ − T₁), c (T₁ − T₂ + T₃ − T₄)),
    ω = W(η) η̇  (body rates from Euler rates),  so  η̈ = W⁻¹ (J⁻¹ (τ − ω × Jω) − Ẇ η̇).

Euler angles are singular at θ = ±π/2; the lessons stay far from it. One RK4 step per 10 ms.

State
-----
| index | name                                | unit  | bounds |
|-------|-------------------------------------|-------|--------|
| 0–2   | `x`, `y`, `z`                       | m     | [−1, 1] (plotting box; z = 0 at the hover height) |
| 3–5   | `psi`, `theta`, `phi`               | rad   | [−π, π) (wrapped) |
| 6–8   | `x_dot`, `y_dot`, `z_dot`           | m/s   | [−2, 2] |
| 9–11  | `psi_dot`, `theta_dot`, `phi_dot`   | rad/s | [−10, 10] |

Input
-----
| index | name          | unit | bounds    |
|-------|---------------|------|-----------|
| 0–3   | `T1` … `T4`   | N    | [0, 0.15] |

Rewards
-------
`quadratic`: ρ = −(x − x_eq)ᵀ Q (x − x_eq) − r ‖u − u_eq‖².

Parameters
----------
m = 0.027 kg, J = diag(2.3951, 2.3951, 3.2347)·10⁻⁵ kg m², a = 0.046 m, c = 0.006 m,
g = 9.81 m/s², rotors 0 to 0.15 N (hover m g / 4 ≈ 0.066 N each), Ts = 0.01 s.

References
----------
The Crazyflie 2 parameters of problems.md; R. Mahony, V. Kumar, P. Corke, "Multirotor aerial
vehicles", IEEE Robotics & Automation Magazine 19(3), 2012.
"""

from dataclasses import dataclass, field

import numpy as np

from lab.systems.base import Binding, Plant
from lab.systems.integrators import rk4, wrap_angle
from lab.systems.rewards import quadratic_reward


@dataclass(frozen=True)
class Quadrotor(Plant):
    m: float = 0.027
    J: np.ndarray = field(default_factory=lambda: np.array([2.3951e-5, 2.3951e-5, 3.2347e-5]))
    arm: float = 0.046
    drag: float = 0.006
    g: float = 9.81
    dt: float = 0.01
    max_thrust: float = 0.15

    name = "quadrotor"
    linearizable = True
    mujoco = Binding(positions=("x", "y", "z", "yaw", "pitch", "roll"), velocities=("x", "y", "z", "yaw", "pitch", "roll"),
                     actuators=("T1", "T2", "T3", "T4"), angles=("yaw", "pitch", "roll"))
    state_names = ("x", "y", "z", "psi", "theta", "phi", "x_dot", "y_dot", "z_dot", "psi_dot", "theta_dot", "phi_dot")
    state_units = ("m", "m", "m", "rad", "rad", "rad", "m/s", "m/s", "m/s", "rad/s", "rad/s", "rad/s")
    input_names = ("T1", "T2", "T3", "T4")
    input_units = ("N", "N", "N", "N")
    rewards = ("quadratic",)
    upright = np.zeros(12)
    x_low = np.array([-1.0] * 3 + [-np.pi] * 3 + [-2.0] * 3 + [-10.0] * 3)
    x_high = -x_low
    roa_axes = (0, 4)  # the region of attraction over (x, θ)
    roa_half_width = (1.0, 1.0)  # θ within ±1 rad: Euler angles are singular at ±π/2
    scene_scale = 5.0

    @property
    def u_low(self) -> np.ndarray:
        return np.zeros(4)

    @property
    def u_high(self) -> np.ndarray:
        return np.full(4, self.max_thrust)

    @property
    def u_eq(self) -> np.ndarray:
        return np.full(4, self.m * self.g / 4)

    def dynamics(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Continuous-time vector field f(x, u), batched over rows."""
        psi, th, ph = x[:, 3], x[:, 4], x[:, 5]
        dpsi, dth, dph = x[:, 9], x[:, 10], x[:, 11]
        T1, T2, T3, T4 = u.T
        sps, cps, sth, cth, sph, cph = np.sin(psi), np.cos(psi), np.sin(th), np.cos(th), np.sin(ph), np.cos(ph)
        thrust = (T1 + T2 + T3 + T4) / self.m
        acc = np.stack([thrust * (cph * sth * cps + sph * sps), thrust * (cph * sth * sps - sph * cps),
                        thrust * cph * cth - self.g], axis=1)
        w = np.stack([dph - dpsi * sth, dth * cph + dpsi * cth * sph, -dth * sph + dpsi * cth * cph], axis=1)
        tau = np.stack([self.arm * (T2 - T4), self.arm * (T3 - T1), self.drag * (T1 - T2 + T3 - T4)], axis=1)
        w_dot = (tau - np.cross(w, w * self.J)) / self.J
        bias = np.stack([-dpsi * dth * cth,
                         -dth * dph * sph - dpsi * dth * sth * sph + dpsi * dph * cth * cph,
                         -dth * dph * cph - dpsi * dth * sth * cph - dpsi * dph * cth * sph], axis=1)
        W = np.zeros((len(x), 3, 3))  # ω = W (ψ̇, θ̇, φ̇)
        W[:, 0, 0], W[:, 0, 2] = -sth, 1.0
        W[:, 1, 0], W[:, 1, 1] = cth * sph, cph
        W[:, 2, 0], W[:, 2, 1] = cth * cph, -sph
        eta_ddot = np.linalg.solve(W, (w_dot - bias)[:, :, None])[:, :, 0]
        return np.concatenate([x[:, 6:], acc, eta_ddot], axis=1)

    def step(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        x_next = rk4(self.dynamics, x, np.clip(u, self.u_low, self.u_high), self.dt)
        x_next[:, 3:6] = wrap_angle(x_next[:, 3:6])
        return x_next

    def linearize(self, x0=upright, u0=None) -> tuple[np.ndarray, np.ndarray]:
        """Continuous-time Jacobians at hover: p̈ ≈ (g θ, −g φ, ΣδT/m), (ψ̈, θ̈, φ̈) ≈ (τ_z/J_z, τ_y/J_y, τ_x/J_x)."""
        A = np.zeros((12, 12))
        A[:6, 6:] = np.eye(6)
        A[6, 4], A[7, 5] = self.g, -self.g
        B = np.zeros((12, 4))
        B[8] = 1.0 / self.m
        B[9] = self.drag * np.array([1, -1, 1, -1]) / self.J[2]
        B[10] = self.arm * np.array([-1, 0, 1, 0]) / self.J[1]
        B[11] = self.arm * np.array([0, 1, 0, -1]) / self.J[0]
        return A, B

    def reward(self, kind: str, q=(1.0,) * 12, r=1.0):
        if kind != "quadratic":
            raise ValueError(f"quadrotor has no reward {kind!r}; allowed: {list(self.rewards)}")
        return quadratic_reward(np.diag(q), r * np.eye(len(self.input_names)), self.u_eq)
