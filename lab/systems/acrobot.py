"""Acrobot (Spong; Sutton & Barto's parameters, the "book" dynamics of Gymnasium's Acrobot).

Description
-----------
Two links in a vertical plane, the first hinged at a fixed pivot, the second at the end of the
first; only the elbow is actuated. With d₁, d₂, φ₁, φ₂ as in Sutton & Barto (1998, Sec. 11.3):

    θ̈₂ = (τ + d₂/d₁ φ₁ − m₂ l₁ lc₂ θ̇₁² sin θ₂ − φ₂) / (m₂ lc₂² + I₂ − d₂²/d₁),   θ̈₁ = −(d₂ θ̈₂ + φ₁) / d₁.

Each 0.2-s sample is integrated by RK4 in 4 substeps of 50 ms (Gymnasium takes one 0.2-s RK4
step; the substeps keep the model close to the physics and to MuJoCo), then the velocities
are clipped to their bounds.

State
-----
| index | name         | unit  | bounds |
|-------|--------------|-------|--------|
| 0     | `theta1`     | rad   | [−π, π), 0 = hanging down (wrapped) |
| 1     | `theta2`     | rad   | [−π, π), relative to link 1 (wrapped) |
| 2     | `theta1_dot` | rad/s | [−4π, 4π] (clipped) |
| 3     | `theta2_dot` | rad/s | [−9π, 9π] (clipped) |

Input
-----
| index | name  | unit | bounds  |
|-------|-------|------|---------|
| 0     | `tau` | N m  | [−1, 1] (discrete {−1, 0, 1} for Q-methods) |

Rewards
-------
The four designs compared in the course (Lawrence), with h = −cos θ₁ − cos(θ₁ + θ₂) the tip's
height over the pivot (in link lengths, −2 … 2) and the velocities normalized by their bounds:

- `sparse` (the default task): 0 when the tip is above the line h > 1, −1 otherwise;
- `l2`: −‖(cos π − cos θ₁, cos 0 − cos θ₂, θ̇₁ / 4π, θ̇₂ / 9π)‖₂;
- `height`: h, the tip's height;
- `linf`: −max((2 − h) / 4, |θ̇₁| / 4π, |θ̇₂| / 9π).

And `quadratic`: ρ = −(x − x_up)ᵀ Q (x − x_up) − r τ², deviations from upright (θ₁ = π, θ₂ = 0),
angles wrapped (the LQR lesson's cost).

Parameters
----------
m₁ = m₂ = 1 kg, l₁ = l₂ = 1 m, lc₁ = lc₂ = 0.5 m, I₁ = I₂ = 1 kg m² (about the centres of mass),
g = 9.8 m/s², Ts = 0.2 s.

References
----------
M. W. Spong, "The swing up control problem for the acrobot", IEEE Control Systems 15(1), 1995;
R. S. Sutton, A. G. Barto, *Reinforcement Learning: An Introduction*, 1998, Sec. 11.3.
"""

from dataclasses import dataclass

import numpy as np

from lab.systems.base import Binding, Plant
from lab.systems.integrators import rk4, wrap_angle


@dataclass(frozen=True)
class Acrobot(Plant):
    m1: float = 1.0
    m2: float = 1.0
    l1: float = 1.0
    lc1: float = 0.5
    lc2: float = 0.5
    I1: float = 1.0
    I2: float = 1.0
    g: float = 9.8
    dt: float = 0.2
    substeps: int = 4
    max_torque: float = 1.0

    name = "acrobot"
    compiled_step = "acrobot"
    linearizable = True
    mujoco = Binding(positions=("shoulder", "elbow"), velocities=("shoulder", "elbow"), actuators=("elbow",),
                     angles=("shoulder", "elbow"))
    state_names = ("theta1", "theta2", "theta1_dot", "theta2_dot")
    state_units = ("rad", "rad", "rad/s", "rad/s")
    input_names = ("tau",)
    input_units = ("N m",)
    rewards = ("sparse", "l2", "height", "linf", "quadratic")
    upright = np.array([np.pi, 0.0, 0.0, 0.0])
    max_speed = np.array([4 * np.pi, 9 * np.pi])
    x_low = np.array([-np.pi, -np.pi, -4 * np.pi, -9 * np.pi])
    x_high = np.array([np.pi, np.pi, 4 * np.pi, 9 * np.pi])
    roa_axes = (0, 1)
    roa_half_width = (0.05, 0.05)  # with |τ| ≤ 1 N m, LQR catches the acrobot only within about 0.01 rad
    scene_scale = 0.32  # the 2-m double link about as tall as the maps are wide

    @property
    def u_low(self) -> np.ndarray:
        return np.array([-self.max_torque])

    @property
    def u_high(self) -> np.ndarray:
        return np.array([self.max_torque])

    def dynamics(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Continuous-time vector field f(x, u), batched over rows."""
        th1, th2, w1, w2 = x.T
        m1, m2, l1, lc1, lc2, I1, I2, g = self.m1, self.m2, self.l1, self.lc1, self.lc2, self.I1, self.I2, self.g
        d1 = m1 * lc1**2 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * np.cos(th2)) + I1 + I2
        d2 = m2 * (lc2**2 + l1 * lc2 * np.cos(th2)) + I2
        phi2 = m2 * lc2 * g * np.cos(th1 + th2 - np.pi / 2)
        phi1 = (-m2 * l1 * lc2 * w2**2 * np.sin(th2) - 2 * m2 * l1 * lc2 * w2 * w1 * np.sin(th2)
                + (m1 * lc1 + m2 * l1) * g * np.cos(th1 - np.pi / 2) + phi2)
        th2_ddot = (u[:, 0] + d2 / d1 * phi1 - m2 * l1 * lc2 * w1**2 * np.sin(th2) - phi2) / (m2 * lc2**2 + I2 - d2**2 / d1)
        th1_ddot = -(d2 * th2_ddot + phi1) / d1
        return np.stack([w1, w2, th1_ddot, th2_ddot], axis=1)

    def compiled_params(self) -> tuple[float, ...]:
        """The scalar factors of `dynamics` as lab/compiled/rollouts.py's `acrobot_step` reads them, each computed
        here as the numpy expression computes it (Python floats, left to right), then the step's constants."""
        m1, m2, l1, lc1, lc2, I1, I2, g = self.m1, self.m2, self.l1, self.lc1, self.lc2, self.I1, self.I2, self.g
        return (m1 * lc1**2, l1**2 + lc2**2, 2 * l1 * lc2, lc2**2, l1 * lc2, m2 * lc2 * g, -m2 * l1 * lc2,
                2 * m2 * l1 * lc2, (m1 * lc1 + m2 * l1) * g, m2 * l1 * lc2, m2 * lc2**2 + I2, m2, I1, I2,
                self.dt / self.substeps, float(self.substeps), self.max_torque, *map(float, self.max_speed))

    def step(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        u = np.clip(u, self.u_low, self.u_high)
        h = self.dt / self.substeps
        for _ in range(self.substeps):
            x = rk4(self.dynamics, x, u, h)
        return np.column_stack([wrap_angle(x[:, :2]), np.clip(x[:, 2:], -self.max_speed, self.max_speed)])

    def linearize(self, x0=upright, u0=(0.0,)) -> tuple[np.ndarray, np.ndarray]:
        """Continuous-time Jacobians at the upright equilibrium: M q̈ = −(∂G/∂q) δq + [0; 1] τ.

        M = [[d₁, d₂], [d₂, m₂ lc₂² + I₂]] at θ₂ = 0, and G = [φ₁; φ₂] the gravity terms, whose
        derivatives at θ₁ = π, θ₂ = 0 are −g [(m₁ lc₁ + m₂ l₁ + m₂ lc₂), m₂ lc₂; m₂ lc₂, m₂ lc₂].
        """
        if not np.allclose(np.asarray(x0, float), self.upright):
            raise ValueError("the acrobot is linearized at its upright equilibrium only")
        m1, m2, l1, lc1, lc2, I1, I2, g = self.m1, self.m2, self.l1, self.lc1, self.lc2, self.I1, self.I2, self.g
        d1 = m1 * lc1**2 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2) + I1 + I2
        d2 = m2 * (lc2**2 + l1 * lc2) + I2
        M = np.array([[d1, d2], [d2, m2 * lc2**2 + I2]])
        dG = -g * np.array([[m1 * lc1 + m2 * l1 + m2 * lc2, m2 * lc2], [m2 * lc2, m2 * lc2]])
        A = np.zeros((4, 4))
        A[:2, 2:] = np.eye(2)
        A[2:, :2] = -np.linalg.solve(M, dG)
        B = np.zeros((4, 1))
        B[2:, 0] = np.linalg.solve(M, [0.0, 1.0])
        return A, B

    def energy(self, x: np.ndarray) -> np.ndarray:
        """E = ½ q̇ᵀ M(q) q̇ − (m₁ lc₁ + m₂ l₁) g cos θ₁ − m₂ lc₂ g cos(θ₁ + θ₂), batched over rows.

        M = [[d₁, d₂], [d₂, m₂ lc₂² + I₂]] as in `dynamics`; the upright rest has E = `upright_energy`.
        """
        th1, th2, w1, w2 = np.atleast_2d(x).T
        m1, m2, l1, lc1, lc2, I1, I2, g = self.m1, self.m2, self.l1, self.lc1, self.lc2, self.I1, self.I2, self.g
        d1 = m1 * lc1**2 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * np.cos(th2)) + I1 + I2
        d2 = m2 * (lc2**2 + l1 * lc2 * np.cos(th2)) + I2
        kinetic = 0.5 * (d1 * w1**2 + 2 * d2 * w1 * w2 + (m2 * lc2**2 + I2) * w2**2)
        potential = -(m1 * lc1 + m2 * l1) * g * np.cos(th1) - m2 * lc2 * g * np.cos(th1 + th2)
        return kinetic + potential

    @property
    def upright_energy(self) -> float:
        """E at the upright rest: (m₁ lc₁ + m₂ (l₁ + lc₂)) g."""
        return (self.m1 * self.lc1 + self.m2 * (self.l1 + self.lc2)) * self.g

    @staticmethod
    def tip_height(x: np.ndarray) -> np.ndarray:
        """h = −cos θ₁ − cos(θ₁ + θ₂): the outer tip over the pivot in link lengths (l₁ = l₂ = 1 m)."""
        return -np.cos(x[..., 0]) - np.cos(x[..., 0] + x[..., 1])

    def summary_of(self, t: np.ndarray, x: np.ndarray) -> dict:
        """The lesson's goals for a rollout (times t, states x): when the tip first gets above the line one link
        over the pivot (h > 1), and for how much of the rollout it stays there."""
        above = self.tip_height(x[1:]) > 1.0
        first = float(t[1:][np.argmax(above)]) if above.any() else None
        return {"above_the_line": {"first_above_s": first, "time_above_fraction": float(above.mean())}}

    def reward(self, kind: str, q=(1.0, 1.0, 0.1, 0.1), r=1.0):
        """The named reward ρ(x, u, x_next), batched; the designs judge the state reached, x_next."""
        w1, w2 = 4 * np.pi, 9 * np.pi
        designs = {
            "sparse": lambda x, u, xn: np.where(self.tip_height(xn) > 1.0, 0.0, -1.0),
            "l2": lambda x, u, xn: -np.sqrt((-1 - np.cos(xn[:, 0])) ** 2 + (1 - np.cos(xn[:, 1])) ** 2
                                            + (xn[:, 2] / w1) ** 2 + (xn[:, 3] / w2) ** 2),
            "height": lambda x, u, xn: self.tip_height(xn),
            "linf": lambda x, u, xn: -np.maximum.reduce([(2 - self.tip_height(xn)) / 4, np.abs(xn[:, 2]) / w1,
                                                          np.abs(xn[:, 3]) / w2]),
        }
        if kind in designs:
            return designs[kind]
        if kind != "quadratic":
            raise ValueError(f"acrobot has no reward {kind!r}; allowed: {list(self.rewards)}")
        Q = np.diag(q)

        def rho(x, u, x_next=None):
            d = x - self.upright
            d[:, :2] = wrap_angle(d[:, :2])
            return -np.einsum("ni,ij,nj->n", d, Q, d) - r * np.einsum("ni,ni->n", u, u)

        return rho
