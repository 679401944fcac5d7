"""DC-motor inverted pendulum, swing-up.

Description
-----------
A mass on a light rod, driven by a DC motor at the pivot. The motor is too weak
to lift the pendulum straight up from hanging down: a good policy swings it back
and forth to gather energy first, then catches it at the top.

    J α̈ = m g l sin α − b α̇ − (K²/R) α̇ + (K/R) u

State
-----
| index | name        | unit  | bounds               |
|-------|-------------|-------|----------------------|
| 0     | `alpha`     | rad   | [−π, π), 0 = upright (wrapped) |
| 1     | `alpha_dot` | rad/s | [−15π, 15π] (saturated) |

Input
-----
| index | name | unit | bounds  |
|-------|------|------|---------|
| 0     | `u`  | V    | [−3, 3] |

Rewards
-------
`quadratic`: ρ(x, u) = −xᵀ Q x − R u², Q = diag(5, 0.1), R = 1 by default.

Parameters
----------
J = 1.91·10⁻⁴ kg m², m = 0.055 kg, g = 9.81 m/s², l = 0.042 m,
b = 3·10⁻⁶ N m s/rad, K = 0.0536 N m/A, R = 9.5 Ω; sampling time Ts = 0.005 s,
one fixed RK4 step per sample.

References
----------
L. Buşoniu, R. Babuška, B. De Schutter, D. Ernst, *Reinforcement Learning and
Dynamic Programming Using Function Approximators*, CRC Press, 2010, Sec. 3.4.5.
"""

import math
from dataclasses import dataclass

import numpy as np

from lab.systems.base import Binding, Drawing, Plant, Shape
from lab.systems.integrators import rk4, wrap_angle
from lab.systems.rewards import quadratic_reward


@dataclass(frozen=True)
class Pendulum(Plant):
    J: float = 1.91e-4
    m: float = 0.055
    g: float = 9.81
    l: float = 0.042
    b: float = 3e-6
    K: float = 0.0536
    R: float = 9.5
    dt: float = 0.005
    max_speed: float = 15 * np.pi
    max_voltage: float = 3.0

    name = "pendulum"
    compiled_step = "pendulum"
    linearizable = True
    mujoco = Binding(positions=("hinge",), velocities=("hinge",), actuators=("motor",), angles=("hinge",))
    state_names = ("alpha", "alpha_dot")
    state_units = ("rad", "rad/s")
    input_names = ("u",)
    input_units = ("V",)
    rewards = ("quadratic",)
    upright = np.array([0.0, 0.0])
    recording_eye = ((0.0, -0.16, 0.0), (0.0, 0.0, 0.0))  # in front of the hinge, the rod's length × 4 away

    @property
    def x_low(self) -> np.ndarray:
        return np.array([-np.pi, -self.max_speed])

    @property
    def x_high(self) -> np.ndarray:
        return np.array([np.pi, self.max_speed])

    @property
    def u_low(self) -> np.ndarray:
        return np.array([-self.max_voltage])

    @property
    def u_high(self) -> np.ndarray:
        return np.array([self.max_voltage])

    def drawing(self, x: np.ndarray) -> Drawing:
        """The rod turning about the hinge (the y axis; α = 0 upright) and the path of its tip."""
        alpha = x[:, 0]
        zero = np.zeros_like(alpha)
        tip = self.l * np.stack([np.sin(alpha), zero, np.cos(alpha)], axis=1)
        return Drawing("pendulum", (Shape("pendulum/rod", "strips", ([[[0.0, 0.0, 0.0], [0.0, 0.0, self.l]]],), 0.002),
                                    Shape("pendulum/mass", "points", ([[0.0, 0.0, self.l]],), 0.006)),
                       self.recording_eye, tip, 0.0006,
                       quaternions=np.stack([zero, np.sin(alpha / 2), zero, np.cos(alpha / 2)], axis=1))

    def angular_acceleration(self, alpha, alpha_dot, u, sin=np.sin):
        """J α̈ = m g l sin α − b α̇ − (K²/R) α̇ + (K/R) u, for arrays (sin = np.sin) or floats (sin = math.sin)."""
        return (self.m * self.g * self.l * sin(alpha) - self.b * alpha_dot - self.K**2 / self.R * alpha_dot
                + self.K / self.R * u) / self.J

    def dynamics(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Continuous-time vector field f(x, u), batched over rows."""
        alpha, alpha_dot = x[:, 0], x[:, 1]
        return np.array((alpha_dot, self.angular_acceleration(alpha, alpha_dot, u[:, 0]))).T

    def step(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """x_{k+1} = f̄(x_k, u_k): one RK4 step of Ts, angle wrapped, speed saturated."""
        u = np.asarray(u).clip(-self.max_voltage, self.max_voltage)
        x_next = rk4(self.dynamics, x, u, self.dt)
        return self.wrap(x_next)

    def step_one(self, x, u: float) -> tuple[float, float]:
        """`step` for one state in plain floats (the online learners' inner loop); same RK4, wrap and limits."""
        u = min(max(float(u), -self.max_voltage), self.max_voltage)
        a, w = float(x[0]), float(x[1])
        f = lambda a, w: (w, self.angular_acceleration(a, w, u, math.sin))  # noqa: E731
        k1 = f(a, w)
        k2 = f(a + 0.5 * self.dt * k1[0], w + 0.5 * self.dt * k1[1])
        k3 = f(a + 0.5 * self.dt * k2[0], w + 0.5 * self.dt * k2[1])
        k4 = f(a + self.dt * k3[0], w + self.dt * k3[1])
        a += self.dt / 6.0 * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0])
        w += self.dt / 6.0 * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1])
        return (a + math.pi) % (2.0 * math.pi) - math.pi, min(max(w, -self.max_speed), self.max_speed)

    def compiled_params(self) -> tuple[float, ...]:
        """The constants of `step_one` as lab/compiled/online.py's `pendulum_step` reads them (computed here, in the
        same order of operations, so that the compiled step is this one)."""
        return (self.m * self.g * self.l, self.b, self.K**2 / self.R, self.K / self.R, self.J, self.dt,
                self.max_voltage, self.max_speed)

    def wrap(self, x: np.ndarray) -> np.ndarray:
        return np.array((wrap_angle(x[:, 0]), x[:, 1].clip(-self.max_speed, self.max_speed))).T

    def linearize(self, x0=upright, u0=(0.0,)) -> tuple[np.ndarray, np.ndarray]:
        """Continuous-time Jacobians A = ∂f/∂x, B = ∂f/∂u at (x0, u0)."""
        alpha0 = float(np.asarray(x0)[0])
        damping = self.b + self.K**2 / self.R
        A = np.array([[0.0, 1.0], [self.m * self.g * self.l * np.cos(alpha0) / self.J, -damping / self.J]])
        B = np.array([[0.0], [self.K / (self.R * self.J)]])
        return A, B

    def reward(self, kind: str, q=(5.0, 0.1), r=1.0):
        """The named reward ρ(x, u, x_next) as a batched function."""
        if kind != "quadratic":
            raise ValueError(f"pendulum has no reward {kind!r}; allowed: {list(self.rewards)}")
        return quadratic_reward(np.diag(q), np.atleast_2d(r))
