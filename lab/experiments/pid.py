"""P, PI and PID on the DC-motor pendulum's angle around hanging down, against the motor's ±3 V, and on the cart's
position (the cart-pole's cart with its pole removed), against ±10 N (the course's PID part: the controller most
industrial loops use, and what the actuator's limit does to its integrator).

The measured output is the pendulum's φ = α − π (wrapped), the angle from hanging down, or the cart's x; the run
steps the setpoint from 0 to `pid.setpoint` at t = 0, from rest, with a constant load `pid.disturbance` on the
input. Its iterates are the controllers'
step responses, all simulated at once on the nonlinear plant (lab/algorithms/pid.py): P, PI, PID with the chosen
anti-windup, and PID with the other choice (none, or back-calculation when none was chosen). python-control gives
the linear picture around the rest state: G(s) = y(s)/u(s), each loop's gain and phase margins, and the linear step
response (no limit; the pendulum's sin φ ≈ φ), drawn beside the simulated one.
"""

from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from lab.algorithms import pid
from lab.algorithms.iterate import Iterate
from lab.experiments.base import Experiment
from lab.experiments.lqr import LQR_LAYOUT
from lab.systems.integrators import wrap_angle


@dataclass(frozen=True)
class Loop:
    """What the PID loop of a plant measures: its rest state, the output there, and the output's name and unit."""

    rest: tuple[float, ...]
    measure: Callable[[np.ndarray], np.ndarray]
    output: str
    unit: str


LOOPS = {"pendulum": Loop((np.pi, 0.0), lambda x: wrap_angle(x[:, 0] - np.pi), "φ", "rad"),
         "cart": Loop((0.0, 0.0), lambda x: x[:, 0], "x", "m")}


def finite_or_none(v) -> float | None:
    v = float(v)
    return v if np.isfinite(v) else None


@dataclass(eq=False)
class PIDExperiment(Experiment):
    layout = LQR_LAYOUT

    @cached_property
    def rows(self) -> list[tuple[str, float, float, float, str]]:
        """(name, K_p, K_i, K_d, anti-windup) of each controller compared."""
        c = self.config.pid
        other = "none" if c.anti_windup != "none" else "back_calculation"
        other_name = "PID, no anti-windup" if other == "none" else "PID, back-calculation"
        return [("P", c.kp, 0.0, 0.0, c.anti_windup), ("PI", c.kp, c.ki, 0.0, c.anti_windup),
                ("PID", c.kp, c.ki, c.kd, c.anti_windup), (other_name, c.kp, c.ki, c.kd, other)]

    @property
    def loop(self) -> Loop:
        return LOOPS[self.config.system]

    def measure(self, x: np.ndarray) -> np.ndarray:
        """The loop's output for rows of states (the pendulum's angle from hanging down, the cart's position)."""
        return self.loop.measure(x)

    @cached_property
    def steps(self) -> int:
        return int(round(self.config.pid.duration_s / self.system.dt))

    @cached_property
    def response(self) -> pid.Response:
        c, p = self.config.pid, self.system
        names, kp, ki, kd, modes = zip(*self.rows)
        gains = pid.Gains(np.array(kp), np.array(ki), np.array(kd), tuple(modes))
        return pid.simulate(p.step, self.measure, gains, self.loop.rest, c.setpoint, self.steps, p.dt, float(p.u_low[0]),
                            float(p.u_high[0]), c.derivative_filter, c.disturbance)

    def figures(self, i: int) -> dict:
        """Row i's step-response figures, its input's extremes and its time at the limit."""
        r, p = self.response, self.system
        at_limit = np.isclose(np.abs(r.u[i]), float(p.u_high[0]))
        return {**pid.step_metrics(r.t, r.y[i], self.config.pid.setpoint), "max_abs_u": float(np.abs(r.u[i]).max()),
                "saturated_s": float(at_limit.sum() * p.dt)}

    def responses(self):
        for i, (name, *_) in enumerate(self.rows):
            yield Iterate(k=i + 1, delta=0.0, label=name, trajectory=self.response.x[i], diagnostics=self.figures(i))

    def done(self, it: Iterate) -> bool:
        return it.k >= min(len(self.rows), self.config.algorithm.max_iter)

    def natural_end(self) -> tuple[int, str]:
        return len(self.rows), "controllers' step responses simulated"

    def plant_tf(self):
        """G(s) = y(s)/u(s) of the linearization at rest (python-control)."""
        import control

        A, B = self.system.linearize(np.array(self.loop.rest))
        return control.ss2tf(A, B, [[1.0, 0.0]], [[0.0]])

    @cached_property
    def analysis(self) -> dict:
        """python-control's view of each loop, linear around the rest state: L = C G with
        C(s) = K_p + K_i/s + K_d s/(τ_f s + 1), its margins, and the linear responses of y to the step and the load
        (the derivative acts on the output only, as in the simulation). Once per run: the page's extra and the
        summary share it."""
        import control

        c = self.config.pid
        G, s = self.plant_tf(), control.tf("s")
        t = self.response.t
        rows: list[dict] = []
        out = {"num": [float(v) for v in np.ravel(G.num[0][0])], "den": [float(v) for v in np.ravel(G.den[0][0])],
               "rows": rows}
        for name, kp, ki, kd, _ in self.rows:
            proportional_integral = kp + (ki / s if ki else 0)
            C = proportional_integral + (kd * s / (c.derivative_filter * s + 1) if kd else 0)
            loop = C * G
            gm, pm, _, _, wgc, _ = control.stability_margins(loop)
            sensitivity = control.feedback(1, loop)
            from_setpoint = control.minreal(G * proportional_integral * sensitivity, verbose=False)
            from_load = control.minreal(G * sensitivity, verbose=False)
            y = (control.forced_response(from_setpoint, t, np.full(len(t), c.setpoint)).outputs
                 + control.forced_response(from_load, t, np.full(len(t), c.disturbance)).outputs)
            rows.append({"controller": name, "gain_margin_db": finite_or_none(20 * np.log10(gm)) if gm > 0
                                else None, "phase_margin_deg": finite_or_none(pm),
                                "crossover_rad_s": finite_or_none(wgc), "linear_y": np.asarray(y, float)})
        return out

    def record_final(self, rec, it: Iterate, rollout=None) -> dict:
        c, linear = self.config.pid, self.analysis
        rows = []
        for i, ((name, kp, ki, kd, mode), lin) in enumerate(zip(self.rows, linear["rows"])):
            rows.append({"controller": name, "kp": kp, "ki": ki, "kd": kd, "anti_windup": mode, **self.figures(i),
                         **{k: v for k, v in lin.items() if k not in ("controller", "linear_y")}})
        rec.document("pid/rows", it.k, "\n".join(
            f"{r['controller']}: overshoot {r['overshoot_pct']:.1f} %, steady-state error "
            f"{r['steady_state_error']:.4f} rad" for r in rows))
        return {"pid": {"setpoint": c.setpoint, "disturbance": c.disturbance, "anti_windup": c.anti_windup,
                        "plant_tf": {"num": linear["num"], "den": linear["den"]}, "rows": rows}}

    def params(self, it: Iterate | None) -> dict[str, np.ndarray]:
        _, kp, ki, kd, _ = zip(*self.rows)
        return {"gains": np.array([kp, ki, kd]).T}
