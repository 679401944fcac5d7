"""Views of the LQR family: gains and Riccati matrices as tables, eigenvalues against the unit circle,
||P_j − P*|| on a log plot, the closed-loop rollout; the scalar discount lesson's J(k); the pendulum's
balance with its region of attraction beside fuzzy Q-iteration's policy.
"""

import html
import time
from collections import deque

import numpy as np

from lab.lqr_experiment import swing_up_reference
from lab.ui import scene as sc
from lab.ui import svg
from lab.ui.plots import Plot, Series
from lab.ui.views import ORDER, SURFACE_PERIOD_S, AnimatedPlantView, View, action_swatches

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
            self.state_plot = Plot(gui, "lqr-states-chart", "closed loop from the lesson's start: states", "t (s)",
                                   "x(t)", [Series(svg.with_unit(n, u), SERIES_COLORS[i % 7], 1.5)
                                            for i, (n, u) in enumerate(zip(system.state_names, units))])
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
            self.state_plot.set(ro.t, *ro.x.T)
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
        super().__init__(session)
        from lab.systems import SYSTEMS

        self.system = SYSTEMS[config.system]()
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


class BalanceView(AnimatedPlantView):
    """LQR on a MuJoCo plant: the plant from your start under the saturated gain, the region of attraction on a
    2-D slice with the live trajectory, u(t) against the input limit; for the pendulum, fuzzy Q-iteration's
    swing-up policy beside the map."""

    trail_origin = sc.SURFACE_ORIGIN
    scene_box = ((-2.0, -0.85, 0.0), (0.65, 0.65, 1.05))  # plant and region of attraction (the pendulum adds a map)

    def __init__(self, session, lesson, config):
        super().__init__(session, lesson, config)
        self.panel = LQRPanel(self, self.system)
        with self.client.gui.add_folder("Saturation", order=ORDER["lesson"] + 750) as folder:
            self.gui.append(folder)
            self.saturation = self.client.gui.add_html("")
        self.reference = None
        self.saturation_of = None
        self.with_reference = config.system == "pendulum"
        self.caption("/captions/roa", "LQR region of attraction", (sc.SURFACE_ORIGIN[0], -0.72, 0))
        if self.with_reference:
            self.scene_box = ((-2.0, -0.85, 0.0), (2.0, 0.65, 1.05))
            self.caption("/captions/policy", "fuzzy Q-iteration (swing-up)", (sc.POLICY_ORIGIN[0], -0.72, 0))

    def _view_controls(self, gui) -> None:
        self.legend = gui.add_html("")

    def policy_of(self, run):
        return run.exp.policy(run.last.K)

    def _restart_animation(self) -> None:
        super()._restart_animation()
        self.saturation_of = None

    def frame(self, dt: float) -> None:
        super().frame(dt)
        run = self.run
        if run is not None and run.last is not None and self.saturation_of != (id(run), tuple(self.start)):
            self._draw_saturation(run)

    def _draw_surfaces(self, run) -> None:
        exp = run.exp
        self.panel.update(run)
        s = self.client.scene
        self.low, self.high = exp.roa_box  # the trail is drawn on the map's own extent
        self.map_captions("roa", exp.roa_axes, self.low, self.high, sc.SURFACE_ORIGIN)
        inside = exp.region_of_attraction(exp.policy(run.last.K))
        img = np.where(inside.T[::-1, :, None], np.array(STABLE, np.uint8), np.array(UNSTABLE, np.uint8)).astype(np.uint8)
        self.put(s.add_image("/roa/map", img, render_width=1.0, render_height=1.0, position=sc.SURFACE_ORIGIN))
        self.roa_fraction = float(inside.mean())
        names = [exp.system.state_names[i] for i in exp.roa_axes]
        swatch = '<span style="display:inline-block;width:10px;height:10px;background:rgb{}"></span>'
        lo, hi = exp.roa_box
        legend = (f'<div style="font-size:12px">map over {names[0]} ∈ [{lo[0]:.3g}, {hi[0]:.3g}] → right, {names[1]} ∈ '
                  f'[{lo[1]:.3g}, {hi[1]:.3g}] → up, the other states at equilibrium. '
                  f'LQR: {swatch.format(STABLE)} caught, {swatch.format(UNSTABLE)} not.</div>')
        readout = f"region of attraction: LQR {100 * self.roa_fraction:.1f} % of the slice"
        if self.with_reference:
            if self.reference is None:
                self.reference = swing_up_reference(exp)
            ref = self.reference
            self.map_captions("policy", (0, 1), exp.system.x_low, exp.system.x_high, sc.POLICY_ORIGIN)
            self.put(s.add_image("/policy/map", sc.policy_image(ref["policy_map"], ref["actions"]), render_width=1.0,
                                 render_height=1.0, position=sc.POLICY_ORIGIN))
            legend += action_swatches(ref["actions"])
            readout += f", fuzzy Q-iteration {100 * float(ref['region_of_attraction'].mean()):.1f} %"
        self.legend.content = legend + f'<div id="roa-readout" style="font-size:12px">{readout}</div>'
        self.drawn = f"run {run.recording.parent.name.rsplit('-', 1)[-1]} · iteration {run.last.k}"

    def _draw_saturation(self, run) -> None:
        exp, system = run.exp, run.exp.system
        self.saturation_of = (id(run), tuple(self.start))
        ro = exp.evaluate(run.last.K, x0=self.start)
        u_lo, u_hi = float(system.u_low[0]), float(system.u_high[0])
        u_name, u_unit = system.input_names[0], system.input_units[0]
        unclipped = exp.unsaturated_input(ro.x[:-1], run.last.K)
        saturated = float(np.mean((unclipped[:, 0] >= u_hi) | (unclipped[:, 0] <= u_lo)))
        t = ro.t[:-1]
        span = u_hi - u_lo  # the axis shows the actuator's range and half as much again either side
        ylim = (u_lo - 0.5 * span, u_hi + 0.5 * span)
        asked = float(np.abs(unclipped[:, 0]).max())
        off = (f"; −sKx reaches {svg.number(float(unclipped[np.abs(unclipped[:, 0]).argmax(), 0]), 3)} {u_unit}, "
               "off the chart" if asked > ylim[1] or -asked < ylim[0] else "")
        u_chart = svg.Chart((0, float(ro.t[-1])), ylim, f"input {u_name}(t): LQR asks, the actuator gives", "t (s)",
                            svg.with_unit(u_name, u_unit),
                            lines=[svg.Line(t, unclipped[:, 0], "#999999", "−sKx (asked)", "4 2"),
                                   svg.Line(t, ro.u[:, 0], "#c0392b", f"{u_name} applied")],
                            hlines=[(u_hi, "#555", f"limit {svg.number(u_hi)} {u_unit}"),
                                    (u_lo, "#555", f"limit {svg.number(u_lo)} {u_unit}")],
                            id="saturation-chart")
        angle = system.state_units.index("rad")
        a_name = system.state_names[angle]
        a_chart = svg.Chart((0, float(ro.t[-1])), (-np.pi, np.pi), f"angle {a_name}(t)", "t (s)", f"{a_name} (rad)",
                            lines=[svg.Line(ro.t, ro.x[:, angle], "#3b6fd4", a_name)], hlines=[(0, "#999", "upright")],
                            id="angle-chart")
        verdict = "held upright" if ro.success else "falls: the saturated LQR cannot catch it"
        start = ", ".join(f"{n} = {v:.2f}" for n, v in zip(system.state_names, self.start))
        self.saturation.content = (f'<div id="saturation-readout" style="font-size:12px">from {start}: {verdict}; '
                                   f'{u_name} on the limit {100 * saturated:.0f} % of the time{html.escape(off)}</div>'
                                   + u_chart.svg() + a_chart.svg())

    def readout_rows(self) -> list[tuple[str, str, str]]:
        return self.panel.readout_rows(self.run)


class QuadrotorView(BalanceView):
    """The quadrotor under LQR about a setpoint the learner drags in the scene; a push knocks it off course."""

    loop_animation = False
    PUSH = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.6, -0.4, 0.3, 0.0, 3.0, -4.0])  # a kick to the velocities

    def __init__(self, session, lesson, config):
        super().__init__(session, lesson, config)
        self.target = np.zeros(3)
        self.scale = self.system.scene_scale
        s = self.client.scene
        self.gizmo = self.put(s.add_transform_controls("/target", scale=0.35, disable_rotations=True,
                                                       position=tuple(np.array(sc.PLANT_ORIGIN) + self.scale * self.target)))
        self.put(s.add_icosphere("/target/ball", radius=0.03, color=(40, 180, 90)))
        t = np.linspace(0, 2 * np.pi, 49)
        ring = np.column_stack([0.45 * np.cos(t), 0.45 * np.sin(t), np.zeros_like(t)])  # wider than the drone
        marks = [*np.stack([ring[:-1], ring[1:]], axis=1), [(0, 0, 0), (0, 0, -sc.PLANT_ORIGIN[2])]]
        self.put(s.add_line_segments("/target/ring", np.array(marks, np.float32), colors=(40, 180, 90), thickness=3,
                                     thickness_units="screen"))
        self.caption("/captions/target", "green ring: the target (drag its arrows)", (sc.PLANT_ORIGIN[0], -0.84, 0))
        self.gizmo.on_update(lambda e: session.post(lambda p=tuple(e.target.position): self._move_target(p)))  # checked in _move_target
        with self.client.gui.add_folder("Flight", order=ORDER["lesson"] + 740) as folder:
            self.gui.append(folder)
            self.push_button = self.client.gui.add_button("push it", hint="knock the quadrotor: a kick to its velocities")
            self.home_button = self.client.gui.add_button("target back to hover", hint="the setpoint back to the origin")
            self.flight = self.client.gui.add_html("")
        session.guard.on_update(self.push_button, lambda _: session.post(self._push))
        session.guard.on_update(self.home_button,
                                lambda _: session.post(lambda: self._move_target(sc.PLANT_ORIGIN, move_gizmo=True)))

    def _move_target(self, scene_position, move_gizmo: bool = False) -> None:
        target = (np.asarray(scene_position, float) - sc.PLANT_ORIGIN) / self.scale
        if target.shape != (3,) or not np.all(np.abs(target) <= self.system.x_high[:3]):  # NaN fails too
            self.session.guard.report(f"target: must lie within ±{self.system.x_high[0]:g} m of the start "
                                      f"(got {np.round(target, 3).tolist()}); kept the previous target")
            self.gizmo.position = tuple(np.asarray(self.target) * self.scale + sc.PLANT_ORIGIN)
            return
        self.target = target
        if move_gizmo:
            self.gizmo.position = tuple(scene_position)

    def _push(self) -> None:
        if self.sim is not None:
            self.sim.set_state(self.sim.state() + self.PUSH)
            self.pushed_at = self.t_anim

    def setpoint(self) -> np.ndarray:
        x_ref = np.zeros(len(self.system.state_names))
        x_ref[:3] = self.target
        return x_ref

    def policy_of(self, run):
        return run.exp.policy(run.last.K, self.setpoint())

    def frame(self, dt: float) -> None:
        super().frame(dt)
        if self.sim is not None:
            x = self.sim.state()
            error = float(np.linalg.norm(x[:3] - self.target))
            self.flight.content = (f'<div id="flight-readout" style="font-size:12px">target ({", ".join(f"{v:.2f}" for v in self.target)}) m; '
                                   f'distance {100 * error:.1f} cm; thrusts {", ".join(f"{u:.3f}" for u in self.policy_of(self.run)(x[None])[0])} N</div>'
                                   if self.run is not None and self.run.last is not None else "")


def lqr_view_for(session, lesson, config) -> View:
    if config.system == "scalar":
        return ScalarLQRView(session, lesson, config)
    from lab.sim import BINDINGS

    if config.system == "quadrotor":
        return QuadrotorView(session, lesson, config)
    if config.system in BINDINGS:  # a MuJoCo model to balance
        return BalanceView(session, lesson, config)
    return LQRView(session, lesson, config)

