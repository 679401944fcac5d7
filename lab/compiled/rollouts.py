"""Greedy rollouts compiled with numba: a run's snapshot iterates rolled out together, at machine speed.

`greedy_rollouts` is lab.algorithms.evaluation.rollouts with the greedy policy of Q̂ = φᵀθ for each row, on a plant with a
compiled step: the pendulum (`online.pendulum_step`, its `step_one`) and the acrobot (`acrobot_step`, its batched
numpy `step` one state at a time, term for term). It fills the states and actions; the caller computes the rewards
with the plant's own batched reward afterwards, as the readable rollout does. The greedy action comes from the same
features, with the Q-values' sums in order (numpy's matmul blocks them): the rollouts agree with the readable ones
to rounding (tests/test_compiled.py).

`rollout_plan(system, basis)` says whether a run can use them.
"""

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from lab.compiled.online import basis_record, pendulum_step, q_values, weights

PENDULUM, ACROBOT = 0, 1


@dataclass(frozen=True)
class RolloutPlan:
    plant_kind: int
    plant: np.ndarray  # the plant's constants (`compiled_params`)
    hold: int  # plant steps per decision (the pendulum held for a sample time)
    basis: tuple  # lab.compiled.online.basis_record
    active: int  # features active at a state


def rollout_plan(system, basis) -> RolloutPlan | None:
    """What `greedy_rollouts` needs for this plant (or a plant held for several steps) and basis, or None."""
    plant, hold = system.held
    kind = {"pendulum": PENDULUM, "acrobot": ACROBOT}.get(plant.compiled_step or "")
    record = basis_record(basis)
    if kind is None or record is None:
        return None
    active = {0: len(record[5]), 1: int(record[5][0]), 2: basis.n_features}[record[0]]
    return RolloutPlan(kind, np.asarray(plant.compiled_params(), float), int(hold), record, active)


@njit(cache=True)
def acrobot_dynamics(th1, th2, w1, w2, u, p, out):
    """lab.systems.acrobot.Acrobot.dynamics for one state, with its scalar factors precomputed by
    `compiled_params` in the order the numpy expression evaluates them."""
    K1, K2, K3, K4, K5, K6, K8, K9, K10, K11, K13, m2, I1, I2 = (p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7],
                                                                p[8], p[9], p[10], p[11], p[12], p[13])
    half_pi = math.pi / 2
    c2, s2 = math.cos(th2), math.sin(th2)
    d1 = K1 + m2 * (K2 + K3 * c2) + I1 + I2
    d2 = m2 * (K4 + K5 * c2) + I2
    phi2 = K6 * math.cos(th1 + th2 - half_pi)
    phi1 = K8 * (w2 * w2) * s2 - K9 * w2 * w1 * s2 + K10 * math.cos(th1 - half_pi) + phi2
    th2_ddot = (u + d2 / d1 * phi1 - K11 * (w1 * w1) * s2 - phi2) / (K13 - (d2 * d2) / d1)
    th1_ddot = -(d2 * th2_ddot + phi1) / d1
    out[0], out[1], out[2], out[3] = w1, w2, th1_ddot, th2_ddot


@njit(cache=True)
def acrobot_step(x, u, p, out):
    """lab.systems.acrobot.Acrobot.step for one state: `substeps` RK4 steps of dt / substeps, the angles wrapped,
    the speeds saturated."""
    h, substeps, u_max, speed1, speed2 = p[14], int(p[15]), p[16], p[17], p[18]
    u = min(max(u, -u_max), u_max)
    k1, k2, k3, k4, y = np.empty(4), np.empty(4), np.empty(4), np.empty(4), np.empty(4)
    z = x.copy()
    for _ in range(substeps):
        acrobot_dynamics(z[0], z[1], z[2], z[3], u, p, k1)
        for i in range(4):
            y[i] = z[i] + 0.5 * h * k1[i]
        acrobot_dynamics(y[0], y[1], y[2], y[3], u, p, k2)
        for i in range(4):
            y[i] = z[i] + 0.5 * h * k2[i]
        acrobot_dynamics(y[0], y[1], y[2], y[3], u, p, k3)
        for i in range(4):
            y[i] = z[i] + h * k3[i]
        acrobot_dynamics(y[0], y[1], y[2], y[3], u, p, k4)
        for i in range(4):
            z[i] = z[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    out[0] = (z[0] + math.pi) % (2.0 * math.pi) - math.pi
    out[1] = (z[1] + math.pi) % (2.0 * math.pi) - math.pi
    out[2] = min(max(z[2], -speed1), speed1)
    out[3] = min(max(z[3], -speed2), speed2)


@njit(cache=True)
def greedy_rollouts(thetas, x0, steps, u_values, plant_kind, plant, hold, basis, active, x, u):
    """lab.algorithms.evaluation.rollouts of the greedy policies of Q̂_s = φᵀθ_s (thetas (S, n_features, m)) from x0[s]:
    fills x (S, steps + 1, d) and u (S, steps)."""
    S, d = x0.shape
    cols, w = np.empty(active, np.int64), np.empty(active)
    q, scratch = np.empty(thetas.shape[2]), np.empty(d)
    for s in range(S):
        x[s, 0] = x0[s]
        for t in range(steps):
            weights(basis, x[s, t], cols, w, scratch)
            q_values(thetas[s], cols, w, q)
            u_t = u_values[np.argmax(q)]
            u[s, t] = u_t
            if plant_kind == PENDULUM:
                x[s, t + 1, 0], x[s, t + 1, 1] = pendulum_step(x[s, t, 0], x[s, t, 1], u_t, plant, hold)
            else:
                acrobot_step(x[s, t], u_t, plant, x[s, t + 1])
