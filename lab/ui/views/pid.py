"""PID on the DC-motor pendulum: the step responses of P, PI, PID and PID with the other anti-windup, overlaid
with python-control's linear response, the inputs against ±3 V, the figures a control engineer reads (overshoot,
rise and settling time, steady-state error, time at the limit, margins), and MuJoCo replaying one of them."""

import html

import numpy as np

from lab.charts import svg
from lab.experiments.pid import LOOPS
from lab.ui import scene as sc
from lab.ui.views.base import CAPTION_Y, ORDER, View
from lab.ui.views.plant_scene import PlantPose, SampleClock

COLORS = ("#d35400", "#8e44ad", "#1f4fb0", "#7f8c8d")  # P, PI, PID, PID with the other anti-windup
LINEAR_COLOR, BOUND_COLOR = "#27ae60", "#555555"


def polynomial(coefficients) -> str:
    """"s² + 1.599 s + 118.6" of [1, 1.599, 118.6] (highest power first; zero terms left out)."""
    powers = {0: "", 1: " s", 2: " s²", 3: " s³"}
    terms, degree = [], len(coefficients) - 1
    for i, c in enumerate(coefficients):
        if abs(c) > 1e-12:
            power = degree - i
            number = "" if np.isclose(c, 1.0) and power else f"{c:.4g}"
            terms.append(f"{number}{powers[power]}".strip())
    return " + ".join(terms) or "0"


def fmt(v, digits: int = 3, unit: str = "") -> str:
    return "–" if v is None else f"{svg.number(v, digits)}{unit}"


class PIDView(View):
    @property
    def scene_box(self):
        """The plant alone (the cart's track is wider than the pendulum)."""
        return ((-2.5, -0.6, 0.0), (-0.3, 0.6, 0.9)) if self.system.name == "cart" else ((-2.4, -0.6, 0.0),
                                                                                          (-0.4, 0.6, 1.0))
    every_iterate = True  # each iterate is one controller's response
    session_plots = ()
    finished_word = "done"
    extras = ("pid_analysis",)

    def __init__(self, session, lesson, config):
        super().__init__(session, lesson, config)
        gui, guard, post = self.client.gui, session.guard, session.post
        with gui.add_folder("View", order=ORDER["View"]) as folder:
            self.gui.append(folder)
            self.animate = session.animate_default
            self.animate_box = gui.add_checkbox("animate plant", self.animate, hint="replay the response in MuJoCo")
            guard.on_update(self.animate_box, lambda e: post(lambda v=bool(e.target.value): setattr(self, "animate", v)))
            self.chosen = "PID"
            self.shown = gui.add_dropdown("controller in MuJoCo", options=["P", "PI", "PID"], initial_value="PID",
                                          hint="whose step response MuJoCo replays")
            guard.on_update(self.shown, lambda e: post(lambda v=str(e.target.value): self._choose(v)))
        with gui.add_folder("Step response", order=ORDER["lesson"]) as folder:
            self.gui.append(folder)
            self.formula = gui.add_html("")
            self.output_chart = gui.add_html("")
            self.input_chart = gui.add_html("")
            self.table = gui.add_html("")
        loop = LOOPS[config.system]
        self.pose = PlantPose(self, self.system, f"MuJoCo {config.system}: {loop.output} = 0 at rest", CAPTION_Y)
        self.responses: list = []  # the run's iterates so far, one per controller
        self.analysis_of, self.replay_at = None, 0
        self.clock = SampleClock()
        self.pose.show(loop.rest)

    def _choose(self, name: str) -> None:
        self.chosen, self.replay_at = name, 0

    def progress_rows(self, run) -> list[tuple[str, str, str]]:
        c = run.config.pid
        return [("controllers simulated", "readout-k", f"{len(self.responses)} of 4"),
                ("K_p, K_i, K_d", "readout-gains", f"{c.kp:g}, {c.ki:g}, {c.kd:g}"),
                ("anti-windup", "readout-anti-windup", c.anti_windup.replace("_", "-"))]

    def evaluation_rows(self, run, gamma_changed: bool = False) -> list[tuple[str, str, str]]:
        return []

    def on_run(self, run) -> None:
        super().on_run(run)
        self.responses, self.analysis_of, self.replay_at = [], None, 0
        names = [row[0] for row in run.exp.rows]
        self.shown.options = names
        if self.chosen not in names:
            self.chosen = "PID"
        if self.system.name == "cart":
            self._setpoint_post(run.config.pid.setpoint)
        self._draw(run)

    def _setpoint_post(self, setpoint: float) -> None:
        """A post on the cart's track at the setpoint, named: where the step response should bring the cart."""
        x, z = sc.PLANT_ORIGIN[0] + setpoint * self.system.scene_scale, sc.PLANT_ORIGIN[2]
        self.put(self.client.scene.add_box("/setpoint", color=(211, 84, 0), dimensions=(0.012, 0.06, 0.2),
                                           position=(x, 0.0, z + 0.08)))
        self.caption("/captions/setpoint", f"setpoint {setpoint:g} m", (x, 0.0, z + 0.19), "bottom-center")

    def on_iterate(self, it) -> None:
        self.responses.append(it)
        self._draw(self.run)

    def frame(self, dt: float) -> None:
        run = self.run
        if run is None:
            return
        if self.analysis_of is not run and run.extras.get("pid_analysis") is not None:
            self.analysis_of = run
            self._draw(run)
        if self.animate:
            self._replay(dt)

    def _replay(self, dt: float) -> None:
        shown = next((it for it in self.responses if it.label == self.chosen), None)
        if shown is None:
            return
        steps = self.clock.due(dt, self.system.dt)
        x = shown.trajectory
        self.pose.show(x[min(self.replay_at, len(x) - 1)])
        self.replay_at += steps
        if self.replay_at > len(x) + int(1.0 / self.system.dt):
            self.replay_at = 0  # again after a second's pause

    # -- drawing ------------------------------------------------------------------------------------------------
    def _draw(self, run) -> None:
        if run is None:
            return
        c, exp = run.config.pid, run.exp
        y, unit, u_unit = exp.loop.output, exp.loop.unit, self.system.input_units[0]
        analysis = run.extras.get("pid_analysis")
        t = exp.response.t
        out_lines, in_lines, rows = [], [], []
        for i, it in enumerate(self.responses):
            color = COLORS[i]
            dash = "5 3" if i == 3 else ""
            out_lines.append(svg.Line(t, exp.measure(it.trajectory), color, it.label, dash, 2.4 if i == 2 else 1.6))
            in_lines.append(svg.Line(t[:-1], exp.response.u[i], color, it.label, dash, 2.4 if i == 2 else 1.4))
            d = it.diagnostics
            margins = analysis["rows"][i] if analysis is not None else {}
            rows.append(
                f'<tr><td style="color:{color};text-align:left">{html.escape(it.label)}</td>'
                f"<td>{fmt(d['overshoot_pct'], 3, ' %')}</td><td>{fmt(d['rise_time_s'])}</td>"
                f"<td>{fmt(d['settling_time_s']) if d['settling_time_s'] is not None else 'not settled'}</td>"
                f"<td>{d['steady_state_error']:.4f}</td><td>{fmt(d['saturated_s'])}</td>"
                f"<td>{fmt(margins.get('gain_margin_db'), 3) if margins else '…'}</td>"
                f"<td>{fmt(margins.get('phase_margin_deg'), 3) if margins else '…'}</td></tr>")
        if analysis is not None:
            out_lines.append(svg.Line(t, analysis["rows"][2]["linear_y"], LINEAR_COLOR,
                                      "PID, linear (python-control: no limit)", "2 3", 1.6))
        drawn = np.concatenate([[0.0, c.setpoint], *(line.y for line in out_lines)])
        lo, hi = float(np.nanmin(drawn)), float(np.nanmax(drawn))
        span = max(hi - lo, 0.05)  # the data, and room above them for the legend's two rows
        self.output_chart.content = svg.Chart(
            (0, c.duration_s), (lo - 0.05 * span, hi + 0.45 * span),
            f"step response: {y} from 0 to {c.setpoint:g} {unit} at t = 0"
            + (f", load {c.disturbance:g} {u_unit}" if c.disturbance else ""),
            "t (s)", f"{y} ({unit})", lines=out_lines,
            hlines=[(c.setpoint, BOUND_COLOR, f"setpoint {c.setpoint:g} {unit}")],
            id="pid-output-chart").svg()
        u_max = float(exp.system.u_high[0])
        self.input_chart.content = svg.Chart(
            (0, c.duration_s), (-1.3 * u_max, 2.4 * u_max), "input u(t), after the limit", "t (s)", f"u ({u_unit})",
            lines=in_lines, hlines=[(u_max, BOUND_COLOR, f"|u| ≤ {u_max:g} {u_unit}"), (-u_max, BOUND_COLOR, "")],
            id="pid-input-chart").svg()
        self.table.content = (
            '<table id="pid-table" style="font-size:12px;text-align:right"><tr><th></th><th>overshoot</th>'
            "<th>rise 10–90 % (s)</th><th>settling ±2 % (s)</th>"
            f"<th>steady-state error ({unit})</th>"
            "<th>at the limit (s)</th><th>gain margin (dB)</th><th>phase margin (°)</th></tr>" + "".join(rows)
            + "</table>")
        if analysis is not None:
            num, den = analysis["num"], analysis["den"]
            self.formula.content = (
                f'<div id="pid-formula" style="font-size:12px">G(s) = {y}(s)/u(s) = {polynomial(num)} / '
                f"({polynomial(den)}) around rest (python-control); C(s) = K_p + K_i/s + "
                f"K_d s/(τ_f s + 1), τ_f = {c.derivative_filter:g} s, the derivative on {y} only. Margins of "
                "L = C G; –: never crossed.</div>")
        else:
            self.formula.content = '<div id="pid-formula" style="font-size:12px">python-control: computing…</div>'
        self.drawn = f"run {run.recording.parent.name.rsplit('-', 1)[-1]} · {len(self.responses)} responses"
