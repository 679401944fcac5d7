"""Balancing a MuJoCo plant with LQR (its region of attraction beside fuzzy Q-iteration's policy), and the quadrotor's hover."""

import html

import numpy as np

from lab.charts import svg
from lab.experiments.reference import swing_up_reference
from lab.ui import scene as sc
from lab.ui.views.base import ORDER, AnimatedPlantView
from lab.ui.views.html import action_swatches
from lab.ui.views.lqr import STABLE, UNSTABLE, LQRPanel


class BalanceView(AnimatedPlantView):
    """LQR on a MuJoCo plant: the plant from your start under the saturated gain, the region of attraction on a
    2-D slice with the live trajectory, u(t) against the input limit; for the pendulum, fuzzy Q-iteration's
    swing-up policy beside the map."""

    map_origin = trail_origin = sc.SURFACE_ORIGIN  # the region of attraction's map, with the plant's trail on it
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
        self.caption("/captions/roa", "LQR region of attraction", (self.map_origin[0], -0.72, 0))
        if self.with_reference:
            self.scene_box = ((-2.0, -0.85, 0.0), (2.0, 0.65, 1.05))
            self.caption("/captions/policy", "fuzzy Q-iteration (swing-up)", (sc.POLICY_ORIGIN[0], -0.72, 0))

    def _view_controls(self, gui) -> None:
        self.legend = gui.add_html("")

    def policy_of(self, run):
        return run.exp.policy(run.last.K)

    def frame(self, dt: float) -> None:
        super().frame(dt)
        run = self.run
        if run is not None and run.last is not None and self.saturation_of != (id(run), tuple(self.start)):
            self._draw_saturation(run)

    def _draw_surfaces(self, run) -> None:
        exp = run.exp
        self.panel.update(run)
        s = self.client.scene
        lo, hi = exp.roa_box
        self.plant_scene.set_map(exp.roa_axes, lo, hi)  # the trail is drawn on the map's own extent
        self.map_captions("roa", exp.roa_axes, lo, hi, self.map_origin)
        inside = exp.region_of_attraction(exp.policy(run.last.K))
        img = np.where(inside.T[::-1, :, None], np.array(STABLE, np.uint8), np.array(UNSTABLE, np.uint8)).astype(np.uint8)
        self.put(s.add_image("/roa/map", img, render_width=1.0, render_height=1.0, position=self.map_origin))
        self.roa_fraction = float(inside.mean())
        names = [exp.system.state_names[i] for i in exp.roa_axes]
        swatch = '<span style="display:inline-block;width:10px;height:10px;background:rgb{}"></span>'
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
    # The drone is drawn 5× its size and flies 5× its metres: its start (0.3, −0.2, 0.1) m is 1.5 scene units right
    # of the target and 1 in front, so the map goes one place further right and the box reaches forward.
    map_origin = trail_origin = sc.POLICY_ORIGIN
    scene_box = ((-2.0, -1.15, 0.0), (1.95, 0.65, 1.05))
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
        sim = self.plant_scene.sim
        if sim is not None:
            sim.set_state(sim.state() + self.PUSH)

    def setpoint(self) -> np.ndarray:
        x_ref = np.zeros(len(self.system.state_names))
        x_ref[:3] = self.target
        return x_ref

    def policy_of(self, run):
        return run.exp.policy(run.last.K, self.setpoint())

    def frame(self, dt: float) -> None:
        super().frame(dt)
        if self.plant_scene.sim is not None:
            x = self.plant_scene.sim.state()
            error = float(np.linalg.norm(x[:3] - self.target))
            self.flight.content = (f'<div id="flight-readout" style="font-size:12px">target ({", ".join(f"{v:.2f}" for v in self.target)}) m; '
                                   f'distance {100 * error:.1f} cm; thrusts {", ".join(f"{u:.3f}" for u in self.policy_of(self.run)(x[None])[0])} N</div>'
                                   if self.run is not None and self.run.last is not None else "")
