"""Wheeled inverted pendulum: a two-wheeled robot balancing its body (the course's LQR vs optSF vs NFQ study).

Description
-----------
A body (the pendulum) hinged on the axle of two wheels that roll without slipping on a plane; the motors drive
both wheels with the same torque τ. With q = (x, θ), x the wheels' position and θ the body's angle from upright
(positive leans the body's top towards +x), Lagrange's equations give

    M(θ) q̈ + C(θ, θ̇) + K(θ) = F,
    M = [[2m_w + 2J_w/r² + m_p,  m_p c cos θ], [m_p c cos θ,  J_p + m_p c²]],
    C = (−m_p c sin θ θ̇², 0),    K = (0, −m_p g c sin θ),    F = (2τ/r, 0).

(The motors' reaction on the body is left out, as in the source's model.) Integrated with one RK4 step per
sample; the MJCF (lab/assets/mjcf/wheeled_pendulum.xml) is the same mechanism: a slide joint x carrying the
wheels' equivalent mass 2m_w + 2J_w/r² and a hinge θ carrying the body.

State
-----
| index | name        | unit  | bounds |
|-------|-------------|-------|--------|
| 0     | `x`         | m     | [−1.5, 1.5] (NFQ fails beyond ±1) |
| 1     | `theta`     | rad   | [−π/2, π/2] (NFQ fails beyond; wrapped to [−π, π)) |
| 2     | `x_dot`     | m/s   | [−3, 3] (plotting box) |
| 3     | `theta_dot` | rad/s | [−8, 8] (plotting box) |

Input
-----
| index | name  | unit | bounds |
|-------|-------|------|--------|
| 0     | `tau` | N m  | [−5, 5] (both wheels together) |

Rewards
-------
`quadratic`: ρ(x, u) = −xᵀ Q x − R τ², the source's Q = diag(8.7, 8.7, 1e-5, 1e-5), R = 4.8 by default.

Parameters
----------
m_w = 0.5 kg (a wheel), m_p = 3.0 kg (the body), g = 9.81 m/s², b = 0.2 m, c = 0.3 m (axle to the body's centre
of mass), r = 0.05 m (wheel radius), J_w = m_w r²/2, J_p = m_p (b² + c²)/12; Ts = 0.01 s.

References
----------
The course's wheeled-inverted-pendulum study (LQR, an imitation-learned optimal state feedback and neural fitted
Q-iteration compared on one cost table); M. Riedmiller, "Neural fitted Q iteration", ECML 2005.
"""

from dataclasses import dataclass

import numpy as np

from lab.systems.base import Binding, Plant
from lab.systems.integrators import rk4, wrap_angle
from lab.systems.rewards import quadratic_reward


@dataclass(frozen=True)
class WheeledPendulum(Plant):
    m_w: float = 0.5
    m_p: float = 3.0
    g: float = 9.81
    b: float = 0.2
    c: float = 0.3
    r: float = 0.05
    dt: float = 0.01
    max_torque: float = 5.0

    name = "wheeled_pendulum"
    linearizable = True
    mujoco = Binding(positions=("drive", "tilt"), velocities=("drive", "tilt"), actuators=("torque",),
                     angles=("tilt",))
    state_names = ("x", "theta", "x_dot", "theta_dot")
    state_units = ("m", "rad", "m/s", "rad/s")
    input_names = ("tau",)
    input_units = ("N m",)
    rewards = ("quadratic",)
    upright = np.zeros(4)
    x_low = np.array([-1.5, -np.pi / 2, -3.0, -8.0])
    x_high = np.array([1.5, np.pi / 2, 3.0, 8.0])
    roa_axes = (1, 3)  # the region of attraction over (θ, θ̇)
    scene_scale = 0.8  # the floor (±0.6 m, the orange line at x = 0) stays clear of the maps
    scene_follow = "base"  # the page keeps the robot in view (the floor slides under it)

    @property
    def J_w(self) -> float:
        return self.m_w * self.r**2 / 2

    @property
    def J_p(self) -> float:
        return self.m_p * (self.b**2 + self.c**2) / 12

    @property
    def base_mass(self) -> float:
        """The translating mass the wheels amount to: 2m_w + 2J_w/r² (their rolling inertia included)."""
        return 2 * self.m_w + 2 * self.J_w / self.r**2

    def mass_matrix(self, th: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
        """M(θ)'s entries m₁₁, m₁₂ = m₂₁ and m₂₂ (batched over θ)."""
        m_p, c = self.m_p, self.c
        return np.full_like(th, self.base_mass + m_p), m_p * c * np.cos(th), self.J_p + m_p * c**2

    @property
    def u_low(self) -> np.ndarray:
        return np.array([-self.max_torque])

    @property
    def u_high(self) -> np.ndarray:
        return np.array([self.max_torque])

    def dynamics(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Continuous-time vector field: q̈ = M(θ)⁻¹ (F − C − K), batched over rows (a 2 × 2 solve in closed form)."""
        _, th, x_dot, th_dot = x.T
        m_p, c, sin = self.m_p, self.c, np.sin(th)
        m11, m12, m22 = self.mass_matrix(th)
        f1 = 2 * u[:, 0] / self.r + m_p * c * sin * th_dot**2
        f2 = m_p * self.g * c * sin
        det = m11 * m22 - m12**2
        x_ddot = (m22 * f1 - m12 * f2) / det
        th_ddot = (m11 * f2 - m12 * f1) / det
        return np.stack([x_dot, th_dot, x_ddot, th_ddot], axis=1)

    def input_gain(self, x: np.ndarray) -> np.ndarray:
        """g(x) = ∂f/∂u (N, 4): the dynamics are affine in τ, f = f₀(x) + g(x) τ (the optimal-control BVP's)."""
        m11, m12, m22 = self.mass_matrix(x[:, 1])
        det = m11 * m22 - m12**2
        out = np.zeros_like(x, dtype=float)
        out[:, 2], out[:, 3] = m22 * (2 / self.r) / det, -m12 * (2 / self.r) / det
        return out

    def step(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """x_{k+1}: one RK4 step of Ts with the torque clipped to ±max_torque, θ wrapped."""
        x_next = rk4(self.dynamics, x, np.clip(u, self.u_low, self.u_high), self.dt)
        x_next[:, 1] = wrap_angle(x_next[:, 1])
        return x_next

    def linearize(self, x0=upright, u0=(0.0,)) -> tuple[np.ndarray, np.ndarray]:
        """Continuous-time Jacobians at upright rest: q̈ ≈ M(0)⁻¹ ((2/r) τ, m_p g c θ)."""
        m_p, c = self.m_p, self.c
        m11, m12, m22 = (float(np.ravel(m)[0]) for m in self.mass_matrix(np.zeros(1)))
        Minv = np.linalg.inv(np.array([[m11, m12], [m12, m22]]))
        A = np.zeros((4, 4))
        A[0, 2] = A[1, 3] = 1.0
        A[2:, 1] = Minv @ [0.0, m_p * self.g * c]
        B = np.zeros((4, 1))
        B[2:, 0] = Minv @ [2 / self.r, 0.0]
        return A, B

    def reward(self, kind: str, q=(8.7, 8.7, 1e-5, 1e-5), r=4.8):
        if kind != "quadratic":
            raise ValueError(f"wheeled_pendulum has no reward {kind!r}; allowed: {list(self.rewards)}")
        return quadratic_reward(np.diag(q), np.atleast_2d(r))
