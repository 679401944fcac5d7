"""Nonlinear MPC on the pendulum: the closed loop period by period in the phase plane with the current plan
dashed, α(t) and u(t) against ±3 V, IPOPT's verdict, iterations and time per solve, and the MuJoCo pendulum at
the state reached."""

import html

import numpy as np

from lab.charts import svg
from lab.ui.views.base import CAPTION_Y, ORDER, View
from lab.ui.views.plant_scene import PlantPose

REALIZED_COLOR, PLAN_COLOR, BOUND_COLOR, GOAL_COLOR = "#1f4fb0", "#d35400", "#555555", "#27ae60"


def unwrapped_parts(angle: np.ndarray, *others: np.ndarray) -> list[tuple[np.ndarray, ...]]:
    """The series cut where the wrapped angle jumps by more than π (a turn through ±π), so that no line crosses
    the chart."""
    breaks = np.flatnonzero(np.abs(np.diff(angle)) > np.pi) + 1
    return list(zip(np.split(angle, breaks), *(np.split(o, breaks) for o in others)))


class NMPCView(View):
    scene_box = ((-2.4, -0.6, 0.0), (-0.4, 0.6, 1.0))  # the pendulum alone
    every_iterate = True  # each period's plan is drawn
    session_plots = ()
    finished_word = "done"

    def __init__(self, session, lesson, config):
        super().__init__(session, lesson, config)
        gui = self.client.gui
        with gui.add_folder("Receding horizon", order=ORDER["lesson"]) as folder:
            self.gui.append(folder)
            self.readout = gui.add_html("")
            self.phase = gui.add_html("")
            self.angle = gui.add_html("")
            self.inputs = gui.add_html("")
        self.pose = PlantPose(self, self.system, "MuJoCo pendulum, α = 0 up", CAPTION_Y)
        self.pose.show(config.evaluation.initial_state)
        self.steps: list = []  # (k, x, u, success, iterations, solve ms, plan)

    def progress_rows(self, run) -> list[tuple[str, str, str]]:
        last = run.last
        c = run.config.nmpc
        return [("control period", "readout-k", str(last.k if last else 0)),
                ("horizon N × T_c", "readout-horizon", f"{c.horizon} × {c.period:g} s = {c.horizon * c.period:g} s"),
                ("terminal cost", "readout-terminal", c.terminal)]

    def evaluation_rows(self, run, gamma_changed: bool = False) -> list[tuple[str, str, str]]:
        return []

    def on_run(self, run) -> None:
        super().on_run(run)
        self.steps = []
        self.pose.show(run.config.evaluation.initial_state)
        self._draw()

    def on_iterate(self, it) -> None:
        d = it.diagnostics
        self.steps.append((it.k, np.array([d["x0"], d["x1"]]), d["u0"], d["success"], d["ipopt_iterations"],
                           d["solve_ms"], it.trajectory))
        self.pose.show(self.steps[-1][1])
        self._draw()
        self.drawn = f"run {self.run.recording.parent.name.rsplit('-', 1)[-1]} · period {it.k}"

    def _draw(self) -> None:
        run = self.run
        if run is None:
            return
        c, p = run.config.nmpc, self.system
        xs = np.array([s[1] for s in self.steps]) if self.steps else np.empty((0, 2))
        t = c.period * np.arange(len(xs))
        lines = [svg.Line(a, w, REALIZED_COLOR, "realized", width=2.4) for a, w in unwrapped_parts(xs[:, 0], xs[:, 1])]
        markers = []
        if self.steps:
            plan = np.array(self.steps[-1][6], float)
            plan[:, 0] = (plan[:, 0] + np.pi) % (2 * np.pi) - np.pi  # drawn wrapped, as the realized angle
            label = f"plan at period {self.steps[-1][0]} (N = {c.horizon})"
            if np.ptp(plan[:, 0]) < 0.02 * 2 * np.pi and np.ptp(plan[:, 1]) < 0.02 * 65:  # a plan to stay put
                markers.append(svg.Marker(float(plan[-1, 0]), float(plan[-1, 1]), PLAN_COLOR, f"{label}: stay"))
            else:
                lines += [svg.Line(a, w, PLAN_COLOR, label, "5 3", 1.8) for a, w in unwrapped_parts(*plan.T)]
        self.phase.content = svg.Chart(
            (-np.pi, np.pi), (-25.0, 40.0), "phase plane: realized (solid) and the current plan (dashed)",
            "α (rad), 0 = up", "α̇ (rad/s)", lines=lines, markers=markers, vlines=[(0.3, GOAL_COLOR, "|α| ≤ 0.3: up"),
                                                               (-0.3, GOAL_COLOR, "")], id="nmpc-phase-chart").svg()
        duration = max(c.duration_s, c.period)
        self.angle.content = svg.Chart(
            (0, duration), (-np.pi, 1.8 * np.pi), "angle α(t)", "t (s)", "α (rad)",
            lines=[svg.Line(tt, a, REALIZED_COLOR, "α", width=2.0) for a, tt in unwrapped_parts(xs[:, 0], t)],
            hlines=[(0.0, GOAL_COLOR, "up")], id="nmpc-angle-chart").svg()
        u_max = float(p.u_high[0])
        u = np.array([s[2] for s in self.steps])
        self.inputs.content = svg.Chart(
            (0, duration), (-1.3 * u_max, 2.2 * u_max), "input u(t), held over each period", "t (s)", "u (V)",
            lines=[svg.Line(np.repeat(t, 2)[1:], np.repeat(u, 2)[:-1], REALIZED_COLOR, "u", width=2.0)]
            if len(u) > 1 else [],
            hlines=[(u_max, BOUND_COLOR, f"|u| ≤ {u_max:g} V"), (-u_max, BOUND_COLOR, "")], id="nmpc-input-chart").svg()
        if self.steps:
            k, _, u0, success, iterations, ms, _ = self.steps[-1]
            median = float(np.median([s[5] for s in self.steps]))
            up = next((s[0] for s in self.steps if abs(s[1][0]) <= 0.3 and abs(s[1][1]) <= 3.0), None)
            text = (f"period {k}: u = {u0:.3g} V; IPOPT {'solved' if success else 'FAILED'} in {iterations} "
                    f"iterations, {ms:.1f} ms (median {median:.1f} ms); "
                    + ("not up yet" if up is None else f"up at t = {(up - 1) * c.period:.2f} s"))
        else:
            text = "building the problem in CasADi…"
        self.readout.content = f'<div id="nmpc-readout" style="font-size:12px">{html.escape(text)}</div>'
