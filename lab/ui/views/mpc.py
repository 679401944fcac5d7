"""MPC against clipped LQR: the closed loop step by step in the phase plane, each step's prediction dashed, the
inputs against their bound, and the two policies u(x) over the state box as maps (MPC's first input, grey where
its QP is infeasible: explicit MPC's regions, in pictures)."""

import html

import numpy as np

from lab.charts import svg
from lab.common.colors import to_uint8, viridis
from lab.ui.views.base import CAPTION_Y, ORDER, View
from lab.ui.views.html import legend_html

MPC_COLOR, PLAN_COLOR, LQR_COLOR, BOUND_COLOR = "#1f4fb0", "#6fa0e8", "#d35400", "#555555"
INFEASIBLE_GREY = np.array([0.6, 0.6, 0.6])
MPC_ORIGIN, LQR_ORIGIN = (-0.7, 0.0, 0.0), (0.7, 0.0, 0.0)


class MPCView(View):
    scene_box = ((-1.3, -0.85, 0.0), (1.3, 0.65, 0.3))
    every_iterate = True  # each MPC step is drawn (its prediction)
    session_plots = ()
    finished_word = "done"
    extras = ("mpc_policy_map",)

    def __init__(self, session, lesson, config):
        super().__init__(session, lesson, config)
        gui = self.client.gui
        with gui.add_folder("Receding horizon", order=ORDER["lesson"]) as folder:
            self.gui.append(folder)
            self.readout = gui.add_html("")
            self.phase = gui.add_html("")
            self.inputs = gui.add_html("")
            self.legend = gui.add_html("")
        self.steps: list = []  # (k, x, u, feasible, prediction)
        self.lqr_loop = None
        self.caption("/captions/mpc-map", "MPC: u₀*(x)", (MPC_ORIGIN[0], CAPTION_Y, 0))
        self.caption("/captions/lqr-map", "clipped LQR: clip(−Kx)", (LQR_ORIGIN[0], CAPTION_Y, 0))
        self.map_of = None

    def progress_rows(self, run) -> list[tuple[str, str, str]]:
        last = run.last
        return [("MPC step", "readout-k", str(last.k if last else 0)),
                ("horizon N", "readout-horizon", str(run.config.mpc.horizon)),
                ("terminal", "readout-terminal", run.config.mpc.terminal)]

    def on_run(self, run) -> None:
        super().on_run(run)
        self.steps = []
        exp = run.exp
        self.lqr_loop = exp.clipped_lqr(np.asarray(run.config.evaluation.initial_state, float))
        self._draw()

    def on_iterate(self, it) -> None:
        d = it.diagnostics
        x = np.array([d["x0"], d["x1"]])
        self.steps.append((it.k, x, d["u0"], d["feasible"], d["osqp_iterations"], it.trajectory))
        self._draw()
        self.drawn = f"run {self.run.recording.parent.name.rsplit('-', 1)[-1]} · step {it.k}"

    def frame(self, dt: float) -> None:
        run = self.run
        if run is not None and self.map_of is not run and run.extras.get("mpc_policy_map") is not None:
            self.map_of = run
            self._draw_maps(run)

    # -- drawing ------------------------------------------------------------------------------------------------
    def _draw(self) -> None:
        run = self.run
        if run is None:
            return
        c = run.config.mpc
        exp = run.exp
        x_lqr, u_lqr = self.lqr_loop
        states = [s[1] for s in self.steps]
        if self.steps:
            A, B = exp.system.linearize()
            last = self.steps[-1]
            states.append(A @ last[1] + B[:, 0] * last[2])  # where the last applied input took the plant
        xs = np.array(states) if states else np.empty((0, 2))
        # MPC wide underneath, clipped LQR thin on top: where the two coincide both stay visible
        lines = [svg.Line(xs[:, 0], xs[:, 1], MPC_COLOR, "MPC, realized", width=4.0)] if len(xs) else []
        prediction = self.steps[-1][5] if self.steps else None
        if prediction is not None and np.isfinite(prediction).all():
            lines.append(svg.Line(prediction[:, 0], prediction[:, 1], PLAN_COLOR, f"MPC's plan (step "
                                  f"{self.steps[-1][0]}, N = {c.horizon})", "5 3", width=2.0))
        lines.append(svg.Line(x_lqr[:, 0], x_lqr[:, 1], LQR_COLOR, "clipped LQR", width=1.4))
        box = c.x_max
        bound = [(box, BOUND_COLOR, f"|x| ≤ {box:g}"), (-box, BOUND_COLOR, "")]
        # room above the box for the legend, so that it covers no part of the state box
        phase = svg.Chart((-1.3 * box, 1.3 * box), (-1.3 * box, 2.1 * box),
                          "phase plane: realized (solid) and predicted (dashed)", "position", "velocity",
                          lines=lines, vlines=bound, hlines=bound, id="mpc-phase-chart")
        k = np.arange(len(self.steps))
        u_lines = [svg.Line(k, np.array([s[2] for s in self.steps]), MPC_COLOR, "MPC, applied", width=4.0)] \
            if self.steps else []
        u_lines.append(svg.Line(np.arange(len(u_lqr)), u_lqr[:, 0], LQR_COLOR, "clipped LQR", width=1.4))
        u_chart = svg.Chart((0, max(c.steps, 1)), (-1.5 * c.u_max, 1.5 * c.u_max), "input u_k", "step k", "u",
                            lines=u_lines, hlines=[(c.u_max, BOUND_COLOR, f"|u| ≤ {c.u_max:g}"),
                                                   (-c.u_max, BOUND_COLOR, "")], id="mpc-input-chart")
        self.phase.content, self.inputs.content = phase.svg(), u_chart.svg()
        infeasible = sum(1 for s in self.steps if not s[3])
        mpc_row = exp.figures(xs, np.array([[s[2]] for s in self.steps]).reshape(-1, 1), infeasible) \
            if self.steps else None
        lqr_row = exp.figures(x_lqr, u_lqr, 0)
        cells = []
        for name, row in (("MPC (so far)", mpc_row), ("clipped LQR", lqr_row)):
            if row is None:
                cells.append(f"<tr><td>{name}</td><td colspan=4>–</td></tr>")
                continue
            cost = "–" if row["cost"] is None else svg.number(row["cost"], 4)
            cells.append(f"<tr><td>{html.escape(name)}</td><td>{row['constraint_violations']}</td>"
                         f"<td>{row['infeasible_steps']}</td><td>{svg.number(row['max_abs_u'], 3)}</td><td>{cost}</td></tr>")
        last_step = self.steps[-1] if self.steps else None
        verdict = "" if last_step is None else (
            f"step {last_step[0]}: QP {'solved' if last_step[3] else 'INFEASIBLE (u held at 0)'} in {last_step[4]} "
            "OSQP iterations")
        self.readout.content = (
            f'<div id="mpc-readout" style="font-size:12px">{html.escape(verdict)}</div>'
            '<table id="mpc-table" style="font-size:12px;text-align:right"><tr><th></th><th>violations</th>'
            "<th>infeasible steps</th><th>max |u|</th><th>cost Σ xᵀQx + uᵀRu</th></tr>" + "".join(cells) + "</table>")

    def _draw_maps(self, run) -> None:
        _, u_mpc, u_lqr = run.extras["mpc_policy_map"]
        u_max, box = run.config.mpc.u_max, run.config.mpc.x_max
        s = self.client.scene
        for name, values, origin in (("/mpc/map", u_mpc, MPC_ORIGIN), ("/lqr/map", u_lqr, LQR_ORIGIN)):
            rgb = viridis(np.nan_to_num(values), -u_max, u_max)
            rgb = np.where(np.isnan(values)[..., None], INFEASIBLE_GREY, rgb)
            img = to_uint8(np.ascontiguousarray(rgb.transpose(1, 0, 2)[::-1]))
            self.put(s.add_image(name, img, render_width=1.0, render_height=1.0, position=origin))
            low, high = np.array([-box, -box]), np.array([box, box])
            self.map_captions(name.split("/")[1], (0, 1), low, high, origin)
        share = float(np.isnan(u_mpc).mean())
        self.legend.content = (legend_html(-u_max, u_max, None, "u on both maps")
                               + f'<div id="mpc-map-note" style="font-size:12px">grey: MPC\'s QP infeasible '
                               f"({100 * share:.0f} % of the box with N = {run.config.mpc.horizon}, terminal "
                               f"{html.escape(run.config.mpc.terminal)})</div>")
