"""PID control, discrete time, with the actuator's limit and anti-windup; step-response figures.

At each sample k, with the error e_k = r − y_k and the measurement y_k,

    P_k = K_p e_k
    D_k = τ_f / (τ_f + T_s) · D_{k−1} − K_d / (τ_f + T_s) · (y_k − y_{k−1})    (derivative of −y, filtered)
    v_k = P_k + I_k + D_k,          u_k = sat(v_k) to [u_low, u_high]
    I_{k+1} = I_k + K_i T_s e_k + (T_s / T_t)(u_k − v_k)                      (back-calculation)

The derivative acts on the measurement (a setpoint step gives no derivative kick) through a first-order filter
of time constant τ_f. Anti-windup: "back_calculation" feeds the saturation's excess back into the integrator with
the tracking time T_t = T_i = K_p / K_i; "clamp" stops integrating while the output is saturated and the error
would drive it further; "none" integrates regardless (integral windup). Source: K. J. Åström, R. M. Murray,
Feedback Systems, 2nd ed., Princeton 2021, ch. 11 (PID control: implementation, integrator windup); K. J. Åström,
T. Hägglund, Advanced PID Control, ISA 2006, ch. 3.
"""

from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

import numpy as np
from pydantic import Field

from lab.common.settings import Settings


class PIDSettings(Settings):
    """PID on the pendulum's angle around hanging down or the cart's position: gains, limit
    handling, the step. Units: the input's (V, N) per the output's (rad, m)."""

    section = "pid"

    kp: float = Field(8.0, ge=0, le=1000, description="proportional gain K_p (input per output)")
    ki: float = Field(40.0, ge=0, le=10_000, description="integral gain K_i (input per output-second)")
    kd: float = Field(0.4, ge=0, le=100, description="derivative gain K_d (input per output per second)")
    derivative_filter: float = Field(0.01, gt=0, le=1, description="time constant τ_f of the derivative's filter, s")
    anti_windup: Literal["back_calculation", "clamp", "none"] = Field(
        "back_calculation", description="what the integrator does at the actuator's limit: back-calculation "
                                        "(T_t = K_p/K_i), clamping, or nothing (windup)")
    setpoint: float = Field(0.7, ge=-2, le=2, description="the step: the pendulum's angle from hanging down (rad) or "
                            "the cart's position (m)")
    disturbance: float = Field(0.0, ge=-10, le=10, description="a constant load added to the input from t = 0 "
                               "(V, N)")
    duration_s: float = Field(5.0, gt=0, le=60, description="length of the step response, s")


ANTI_WINDUP = ("back_calculation", "clamp", "none")


@dataclass(frozen=True)
class Gains:
    """One row per controller: K_p, K_i, K_d (arrays of the same length) and each row's anti-windup."""

    Kp: np.ndarray
    Ki: np.ndarray
    Kd: np.ndarray
    anti_windup: tuple[str, ...]


@dataclass(frozen=True)
class Response:
    t: np.ndarray  # (T + 1,)
    y: np.ndarray  # (C, T + 1) the measured output of each controller's loop
    u: np.ndarray  # (C, T) the input applied (after the limit)
    v: np.ndarray  # (C, T) the controller's output before the limit
    x: np.ndarray  # (C, T + 1, n) the plant's states


def simulate(step: Callable[[np.ndarray, np.ndarray], np.ndarray], measure: Callable[[np.ndarray], np.ndarray],
             gains: Gains, x0, setpoint: float, steps: int, dt: float, u_low: float, u_high: float,
             derivative_filter: float = 0.01, disturbance: float = 0.0) -> Response:
    """Every controller's loop at once (rows), from x₀ with the setpoint r from t = 0 and a constant disturbance d
    added to the plant's input (a load): the plant sees sat(v) + d."""
    Kp, Ki, Kd = (np.asarray(g, float) for g in (gains.Kp, gains.Ki, gains.Kd))
    rows = len(Kp)
    mode = np.array(gains.anti_windup)
    Tt = np.where(Ki > 0, Kp / np.where(Ki > 0, Ki, 1.0), np.inf)
    back = (mode == "back_calculation") & np.isfinite(Tt) & (Tt > 0)
    clamp = mode == "clamp"
    x = np.tile(np.asarray(x0, float), (rows, 1))
    y = measure(x)
    integral, derivative, y_prev = np.zeros(rows), np.zeros(rows), y.copy()
    xs, ys, us, vs = [x], [y], [], []
    for _ in range(steps):
        e = setpoint - y
        derivative = (derivative_filter * derivative - Kd * (y - y_prev)) / (derivative_filter + dt)
        v = Kp * e + integral + derivative
        u = np.clip(v, u_low, u_high)
        pushing_further = (u != v) & (np.sign(e) == np.sign(v))
        integral = integral + np.where(clamp & pushing_further, 0.0, Ki * dt * e)
        integral = integral + np.where(back, dt / np.where(back, Tt, 1.0) * (u - v), 0.0)
        y_prev = y
        x = step(x, (u + disturbance)[:, None])
        y = measure(x)
        xs.append(x)
        ys.append(y)
        us.append(u)
        vs.append(v)
    return Response(dt * np.arange(steps + 1), np.stack(ys, 1), np.stack(us, 1), np.stack(vs, 1), np.stack(xs, 1))


def step_metrics(t: np.ndarray, y: np.ndarray, setpoint: float, y0: float = 0.0, band: float = 0.02,
                 tail: float = 0.1) -> dict[str, float | None]:
    """Overshoot (% of the step), rise time (10 % to 90 %), settling time (into ±band of the step and staying),
    and the steady-state error r − mean(y) over the last `tail` of the run, for one response."""
    size = setpoint - y0
    s = (y - y0) / size  # the response as a fraction of the step
    overshoot = max(0.0, float(s.max()) - 1.0) * 100
    first = lambda cond: float(t[np.argmax(cond)]) if cond.any() else None  # noqa: E731
    t10, t90 = first(s >= 0.1), first(s >= 0.9)
    outside = np.flatnonzero(np.abs(s - 1.0) > band)
    settled = 0.0 if not len(outside) else (float(t[outside[-1] + 1]) if outside[-1] + 1 < len(t) else None)
    steady = float(setpoint - y[-max(1, int(round(tail * len(y)))) :].mean())
    return {"overshoot_pct": overshoot, "rise_time_s": None if t10 is None or t90 is None else t90 - t10,
            "settling_time_s": settled, "steady_state_error": steady}
