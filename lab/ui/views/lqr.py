"""Views of the LQR family: gains and Riccati matrices as tables, eigenvalues against the unit circle,
||P_j − P*|| on a log plot, the closed-loop rollout; the scalar discount lesson's J(k); the pendulum's
balance with its region of attraction beside fuzzy Q-iteration's policy."""

import html
import time
from collections import deque

import numpy as np

from lab.charts import svg
from lab.ui.plots import Plot, Series
from lab.ui.views.base import ORDER, SURFACE_PERIOD_S, View

TRAIL_ITERATES = 200  # the eigenvalues of the last iterates drawn as a grey path (and all that is kept)
SERIES_COLORS = ["#3b6fd4", "#c0392b", "#27ae60", "#8e44ad", "#e67e22", "#16a085", "#7f8c8d"]
STABLE, UNSTABLE = (60, 170, 90), (200, 70, 60)


def stability_text(exp, K) -> tuple[bool, str]:
    rho = float(np.abs(exp.closed_loop_eigenvalues(K)).max())
    if rho < 1:
        return True, f"stabilizing: spectral radius of A − BK is {rho:.4f} < 1"
    return False, f"NOT stabilizing: spectral radius of A − BK is {rho:.4f} ≥ 1, the closed loop diverges"


class LQRPanel:
    """The panel every LQR-family lesson shares: status, K_j, P_j, K*, eigenvalues, convergence and rollout plots."""

    def __init__(self, view, system):
        gui = view.client.gui
        self.system = system
        with gui.add_folder("LQR", order=ORDER["lesson"] + 800) as folder:
            view.gui.append(folder)
            self.status = gui.add_html("")
            self.matrices = gui.add_html("")
            self.error_plot = Plot(gui, "lqr-error-chart", "‖P_j − P*‖_F per iteration (log axis)", "iteration j",
                                   "‖P_j − P*‖_F", [Series("this algorithm", "#3b6fd4", 2.0),
                                                    Series("policy iteration", "#c0392b", 2.0, "5 3")],
                                   log_y=True, x_integer=True, empty_text="P_j = P* exactly (nothing to draw on a log axis)")
            units = system.state_units
            groups = {u: [i for i, v in enumerate(units) if v == u] for u in dict.fromkeys(units)}
            self.state_plots = [  # one chart per unit: 12 states in m, rad, m/s and rad/s do not share an axis
                (rows, Plot(gui, "lqr-states-chart" + ("" if k == 0 else f"-{k}"),
                            f"closed loop from the lesson's start: states in {u}" if len(groups) > 1 else
                            "closed loop from the lesson's start: states", "t (s)", svg.with_unit("x(t)", u),
                            [Series(system.state_names[i], SERIES_COLORS[j % 7], 1.5) for j, i in enumerate(rows)]))
                for k, (u, rows) in enumerate(groups.items())]
            self.input_plot = Plot(gui, "lqr-inputs-chart", "closed loop from the lesson's start: inputs", "t (s)",
                                   "u(t)", [Series(svg.with_unit(n, u), SERIES_COLORS[(i + 3) % 7], 1.5)
                                            for i, (n, u) in enumerate(zip(system.input_names, system.input_units))])

    def update(self, run) -> None:
        exp, it = run.exp, run.last
        K_star, P_star, _ = exp.optimum
        ok, text = stability_text(exp, it.K)
        color = "#1e8449" if ok else "#c0392b"
        self.status.content = f'<div id="lqr-status" style="font-size:12px;color:{color}">{html.escape(text)}</div>'
        s = self.system
        x_names, u_names = list(s.state_names), list(s.input_names)
        parts = [svg.matrix_table(exp.applied_gain(it.K), "lqr-K", f"gain s·K<sub>{it.k}</sub> (u = −s K x)", u_names, x_names),
                 svg.matrix_table(K_star, "lqr-K-star", "K* (discounted DARE)", u_names, x_names),
                 svg.matrix_table(it.P, "lqr-P", f"P<sub>{it.k}</sub>", x_names, x_names, 3)]
        if len(P_star) > 1:
            parts.append(svg.matrix_table(P_star, "lqr-P-star", "P*", x_names, x_names, 3))
        parts.append(svg.eigenvalue_plot(exp.closed_loop_eigenvalues(it.K), "lqr-eigenvalues"))
        self.matrices.content = "".join(parts)
        h = [e for e in run.history if "error" in e]
        self.error_plot.set(np.array([e["k"] for e in h], float), np.array([e["error"] for e in h], float),
                            np.array([e.get("error_pi") if e.get("error_pi") is not None else np.nan for e in h], float))
        ro = run.rollout
        if ro is not None:
            for rows, plot in self.state_plots:
                plot.set(ro.t, *ro.x[:, rows].T)
            self.input_plot.set(ro.t[:-1], *ro.u.T)

    @staticmethod
    def readout_rows(run) -> list[tuple[str, str, str]]:
        if run is None or run.last is None:
            return []
        d = run.last.diagnostics
        return [("spectral radius", "readout-rho", f"{d['spectral_radius']:.4f}"),
                ("gain error", "readout-gain-error", f"{d['gain_error']:.2e}")]


class LQRView(View):
    """A linear plant with no 3-D model: the complex plane in the scene, eigenvalues of A − BK_j moving per iteration."""

    scene_box = ((-1.35, -1.6, 0.0), (1.35, 1.35, 0.05))
    elevation = 1.25  # nearly from above: the complex plane

    def __init__(self, session, lesson, config):
        super().__init__(session, lesson, config)
        from lab.systems import PLANTS

        self.system = PLANTS[config.system]()
        self.panel = LQRPanel(self, self.system)
        self.shown = None
        self.drawn_at = 0.0
        self.trail: deque[np.ndarray] = deque(maxlen=TRAIL_ITERATES)
        s = self.client.scene
        t = np.linspace(0, 2 * np.pi, 97)
        circle = np.column_stack([np.cos(t), np.sin(t), np.zeros_like(t)])
        self.put(s.add_line_segments("/plane/unit_circle", np.stack([circle[:-1], circle[1:]], axis=1).astype(np.float32),
                                     colors=(80, 80, 80), thickness=2, thickness_units="screen"))
        axes = np.array([[[-1.3, 0, 0], [1.3, 0, 0]], [[0, -1.3, 0], [0, 1.3, 0]]], np.float32)
        self.put(s.add_line_segments("/plane/axes", axes, colors=(190, 190, 190), thickness=1, thickness_units="screen"))
        self.caption("/captions/plane", "eigenvalues of A − BK_j (grey: earlier j)", (0, -1.38, 0))
        self.caption("/captions/re", "Re", (1.32, 0, 0), "center-left")
        self.caption("/captions/im", "Im", (0, 1.32, 0), "bottom-center")

    def on_run(self, run) -> None:
        super().on_run(run)
        self.shown, self.trail = None, deque(maxlen=TRAIL_ITERATES)

    def on_iterate(self, it) -> None:
        self.trail.append(self.run.exp.closed_loop_eigenvalues(it.K))

    def frame(self, dt: float) -> None:
        run = self.run
        if run is None or run.last is None:
            return
        key = (id(run), run.last.k, run.summary is not None)
        if key == self.shown or (not run.stopped and time.monotonic() - self.drawn_at < SURFACE_PERIOD_S):
            return
        self.shown, self.drawn_at = key, time.monotonic()
        self.panel.update(run)
        self._draw_scene(run)
        self.drawn = f"run {run.recording.parent.name.rsplit('-', 1)[-1]} · iteration {run.last.k}"

    def _draw_scene(self, run) -> None:
        s = self.client.scene
        z = run.exp.closed_loop_eigenvalues(run.last.K)
        scale = max(1.0, float(np.abs(z).max()))
        pts = np.column_stack([z.real, z.imag, np.full(len(z), 0.01)]) / [scale, scale, 1]
        colors = np.array([STABLE if abs(v) < 1 else UNSTABLE for v in z], np.uint8)
        self.put(s.add_point_cloud("/plane/eigenvalues", pts.astype(np.float32), colors=colors, point_size=0.07,
                                   point_shape="circle"))
        if len(self.trail) > 1:
            path = np.concatenate(self.trail)
            trail = np.column_stack([path.real, path.imag, np.zeros(len(path))]) / [scale, scale, 1]
            self.put(s.add_point_cloud("/plane/trail", trail.astype(np.float32), colors=(150, 150, 150), point_size=0.02,
                                       point_shape="circle"))

    def readout_rows(self) -> list[tuple[str, str, str]]:
        return self.panel.readout_rows(self.run)


class ScalarLQRView(LQRView):
    """The discount lesson: J(k) with k* and your k, both trajectories, k*(γ), and a warning when k* does not stabilize."""

    GAMMAS = np.linspace(0.05, 1.0, 96)
    GAINS = np.linspace(-1.0, 5.0, 241)
    session_plots = ("delta",)

    def evaluation_rows(self, run, gamma_changed: bool = False) -> list[tuple[str, str, str]]:
        return []  # the lesson is J(k) and the closed loop from x₀, drawn in its own charts

    def __init__(self, session, lesson, config):
        super().__init__(session, lesson, config)
        with self.client.gui.add_folder("Discount and stability", order=ORDER["lesson"] + 750) as folder:
            self.gui.append(folder)
            self.charts = self.client.gui.add_html("")
        self.curve_of = None

    def frame(self, dt: float) -> None:
        before = self.shown
        super().frame(dt)
        if self.shown != before:
            self._draw_charts(self.run)

    def _draw_charts(self, run) -> None:
        exp = run.exp
        a, b, gamma = exp.system.a, exp.system.b, exp.config.gamma
        k_star = float(exp.optimum[0][0, 0])
        k_learned = None if exp.config.algorithm.name == "lqr" else float(run.last.K[0, 0])
        k_own = exp.config.lqr.k
        J = exp.cost_of_gain(self.GAINS)
        finite = J[np.isfinite(J)]
        top = float(min(finite.max(), 20 * finite.min())) if finite.size else 10.0
        # gains where J = ∞: γ (a − bk)² ≥ 1, i.e. outside (a ∓ 1/√γ) / b
        lo, hi = (a - 1 / np.sqrt(gamma)) / b, (a + 1 / np.sqrt(gamma)) / b
        markers = [svg.Marker(k_star, float(exp.cost_of_gain(k_star)), "#c0392b", f"k* = {k_star:.3f}")]
        if k_own is not None:
            markers.append(svg.Marker(k_own, float(exp.cost_of_gain(k_own)), "#e67e22", f"your k = {k_own:.2f}"))
        if k_learned is not None:
            markers.append(svg.Marker(k_learned, float(exp.cost_of_gain(k_learned)), "#8e44ad",
                                      f"k_{run.last.k} = {k_learned:.3f}"))
        cost = svg.Chart((self.GAINS[0], self.GAINS[-1]), (0, top), f"J(k), γ = {gamma:g}", "gain k", "J(k)",
                         lines=[svg.Line(self.GAINS, J)], markers=markers,
                         bands=[(self.GAINS[0], lo, "J = ∞"), (hi, self.GAINS[-1], "J = ∞")],
                         vlines=[((a - 1) / b, "#555", "|a − bk| = 1"), ((a + 1) / b, "#555", "|a − bk| = 1")],
                         id="lqr-cost-chart")
        steps = 30
        t = np.arange(steps + 1)
        lines = [svg.Line(t, exp.closed_loop_trajectory(k_star, steps), "#c0392b", "k*")]
        if k_own is not None:
            lines.append(svg.Line(t, exp.closed_loop_trajectory(k_own, steps), "#e67e22", "your k", "4 2"))
        if k_learned is not None:
            lines.append(svg.Line(t, exp.closed_loop_trajectory(k_learned, steps), "#8e44ad", "learned k", "5 3", 1.4))
        traj = svg.Chart((0, steps), (-2, 2), "closed loop x_t = (a − bk)ᵗ x₀", "t", "x_t", lines=lines,
                         hlines=[(0, "#999", "")], id="lqr-trajectory-chart")
        if self.curve_of != id(run):
            self.curve = exp.optimal_gain_vs_gamma(self.GAMMAS)
            self.curve_of = id(run)
        unstable = np.abs(a - b * self.curve) >= 1
        threshold = float(self.GAMMAS[np.argmin(unstable)]) if unstable.any() and not unstable.all() else None
        kg = svg.Chart((0, 1), (0, float(self.curve.max()) * 1.2), "discounted-optimal k*(γ)", "γ", "k*",
                       lines=[svg.Line(self.GAMMAS, self.curve, "#c0392b")],
                       markers=[svg.Marker(gamma, k_star, "#c0392b", f"γ = {gamma:g}")],
                       hlines=[((a - 1) / b, "#555", "k = (a − 1)/b: below it |a − bk| ≥ 1")],
                       bands=[(0, threshold, "k* does not stabilize")] if threshold else [], id="lqr-gamma-chart")
        closed = a - b * k_star
        if abs(closed) >= 1:
            warning = (f'<div id="lqr-warning" style="color:#c0392b;font-weight:bold">With γ = {gamma:g} the "optimal" '
                       f'gain k* = {k_star:.3f} does not stabilize the plant: |a − b k*| = {abs(closed):.3f} ≥ 1. '
                       f'x<sub>t</sub> grows, yet its discounted cost J(k*) = {float(exp.cost_of_gain(k_star)):.3g} is '
                       'finite.</div>')
        else:
            warning = (f'<div id="lqr-warning" style="color:#1e8449">k* = {k_star:.3f} stabilizes the plant: '
                       f'|a − b k*| = {abs(closed):.3f} &lt; 1.</div>')
        own = ""
        if k_own is not None:
            J_own = float(exp.cost_of_gain(k_own))
            own = (f'<div id="lqr-own" style="font-size:12px">your k = {k_own:.2f}: J = {"∞" if not np.isfinite(J_own) else f"{J_own:.4g}"}'
                   f', |a − bk| = {abs(a - b * k_own):.3f} ({"stable" if abs(a - b * k_own) < 1 else "unstable"})</div>')
        learned = ""
        if k_learned is not None:
            learned = (f'<div id="lqr-learned" style="font-size:12px">learned gain after {run.last.k} iterations: '
                       f'k = {k_learned:.4f}, discounted LQR k* = {k_star:.4f} (difference {k_learned - k_star:+.4f})</div>')
        self.charts.content = warning + learned + own + cost.svg() + traj.svg() + kg.svg()
