"""Energy-based swing-up with an LQR catch: the acrobot's classical baseline (Spong 1994, 1995).

Far from the top, collocated partial feedback linearization (PFL) makes the elbow follow

    θ̈₂ = v,   v = −k_p θ₂ − k_d θ̇₂,

and an energy term pumps the total energy E toward that of the upright rest, E_top:

    τ = (v − a(x)) / b(x) − k_e (E − E_top) θ̇₂,

with θ̈₂ = a(x) + b(x) τ the model's affine dependence on the torque. The elbow's power is τ θ̇₂,
so the energy term alone gives Ė = −k_e (E − E_top) θ̇₂², which drives E to E_top; with θ₂ held
near 0 the two links then swing as one pendulum with the energy of the top, toward the top.
Near it, where (x − x_up)ᵀ P (x − x_up) < catch, the discrete LQR u = −K (x − x_up) of the
sampled linearization takes over. Both are clipped to |τ| ≤ τ_max. The law is memoryless (the
switch is a test on the state, no mode is stored), as in Drake's AcrobotSpongController.

The hanging rest is a fixed point of the swing-up law (v, θ̇₂ and so τ vanish there); a state
exactly there gets full torque, the nudge that every real start has.

References
----------
M. W. Spong, "Swing up control of the acrobot", Proc. IEEE ICRA, 1994, pp. 2356–2361;
M. W. Spong, "The swing up control problem for the acrobot", IEEE Control Systems 15(1), 1995.
"""

from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np
from pydantic import Field

from lab.algorithms import lqr
from lab.algorithms.iterate import Iterate
from lab.common.settings import Settings, Weight
from lab.systems.integrators import wrap_angle
from lab.systems.linear import zero_order_hold


class SwingUpSettings(Settings):
    """The acrobot's energy-based swing-up with an LQR catch."""

    section = "swing_up"

    max_torque: float = Field(10.0, gt=0, le=20, description="the baseline's motor: |τ| ≤ this, N m (the learners "
                              "have 1 N m)")
    k_p: float = Field(3.0, ge=0, le=200, description="elbow stiffness k_p of θ̈₂ = −k_p θ₂ − k_d θ̇₂, 1/s²")
    k_d: float = Field(2.0, ge=0, le=200, description="elbow damping k_d of θ̈₂ = −k_p θ₂ − k_d θ̇₂, 1/s")
    k_e: float = Field(2.0, ge=0, le=200, description="energy gain k_e of τ_e = −k_e (E − E_top) θ̇₂")
    catch: float = Field(1000.0, gt=0, le=1e6, description="the LQR acts where (x − x_up)ᵀ P (x − x_up) < this")
    q: list[Weight] = Field([10.0, 10.0, 1.0, 1.0], min_length=4, max_length=4,
                            description="diagonal of the catching LQR's Q")
    r: float = Field(1.0, gt=0, le=1e6, description="the catching LQR's R")



@dataclass(frozen=True)
class EnergySwingUp:
    """The hybrid controller τ = π(x), batched over rows of x: energy pumping with PFL, LQR near the top."""

    plant: Any  # an Acrobot (its dt is the control period, its max_torque the motor)
    K: np.ndarray  # (1, 4) discrete LQR gain at the top
    P: np.ndarray  # (4, 4) its Riccati solution, whose level sets define the catch region
    k_p: float
    k_d: float
    k_e: float
    catch: float

    def deviation(self, x: np.ndarray) -> np.ndarray:
        d = np.atleast_2d(x) - self.plant.upright
        d[:, :2] = wrap_angle(d[:, :2])
        return d

    def catching(self, x: np.ndarray) -> np.ndarray:
        """Where the LQR acts: (x − x_up)ᵀ P (x − x_up) < catch."""
        d = self.deviation(x)
        return np.einsum("ni,ij,nj->n", d, self.P, d) < self.catch

    def pfl_torque(self, x: np.ndarray, v: np.ndarray) -> np.ndarray:
        """The torque that gives θ̈₂ = v, from θ̈₂ = a(x) + b(x) τ (the model is affine in τ)."""
        n = len(x)
        a = self.plant.dynamics(x, np.zeros((n, 1)))[:, 3]
        b = self.plant.dynamics(x, np.ones((n, 1)))[:, 3] - a
        return (v - a) / b

    def swing_up_torque(self, x: np.ndarray) -> np.ndarray:
        p = self.plant
        theta2, theta2_dot = wrap_angle(x[:, 1]), x[:, 3]
        v = -self.k_p * theta2 - self.k_d * theta2_dot
        E = p.energy(x)
        tau = self.pfl_torque(x, v) - self.k_e * (E - p.upright_energy) * theta2_dot
        at_hanging_rest = E <= -p.upright_energy + 1e-12
        return np.where(at_hanging_rest, p.max_torque, tau)

    def __call__(self, x: np.ndarray) -> np.ndarray:
        x = np.atleast_2d(np.asarray(x, float))
        tau = np.where(self.catching(x), -(self.deviation(x) @ self.K.T)[:, 0], self.swing_up_torque(x))
        return np.clip(tau, -self.plant.max_torque, self.plant.max_torque)[:, None]


def sampled_linearization(plant) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) of x_{k+1} − x_up ≈ A (x_k − x_up) + B τ_k: the zero-order hold of the upright linearization."""
    A, B = plant.linearize(plant.upright, np.zeros(1))
    return zero_order_hold(A, B, plant.dt)


def run(plant, Q: np.ndarray, R: np.ndarray, k_p: float, k_d: float, k_e: float, catch: float) -> Iterator[Iterate]:
    """Design the controller: the discrete LQR of the zero-order-hold linearization at the top, at the plant's
    sampling time. One iterate (a design, not an iteration) with K and P; `EnergySwingUp` is the controller."""
    K, P, E = lqr.dlqr(*sampled_linearization(plant), Q, R)
    yield Iterate(k=1, delta=0.0, P=P, K=K, diagnostics={"spectral_radius": float(np.abs(E).max())})

