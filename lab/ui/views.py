"""Lesson views: what a lesson draws in the scene and in its own panel, given the session's run.

A view is built for one lesson and removed when the learner picks another. The session calls
`on_run(run)` when a run starts, `on_iterate(it)` for every iterate, and `frame(dt)` about
20 times a second (inside `client.atomic()`); a view never runs the algorithm itself.
"""

import html
import time
from collections import deque

import numpy as np

from lab.colors import action_colors, to_uint8, viridis
from lab.experiment import Slice
from lab.sim import BINDINGS, MujocoPlant
from lab.systems import SYSTEMS
from lab.ui import scene as sc
from lab.ui import svg

# The tab's top-level folders, in this order whatever the tab did before (viser's default order is a counter shared
# by every tab of the server, so a folder made later in a busy server would sort after a lesson's panels). A lesson's
# own folders take ORDER["lesson"] + 0 … 899.
ORDER = {"Run": 10, "Parameters": 20, "View": 30, "lesson": 100, "Plots": 1000}
SURFACE_PERIOD_S = 0.2  # while a run goes on, surfaces redraw at most 5 times a second; the plant at the frame rate


def legend_html(lo: float, hi: float, actions: np.ndarray | None, label: str) -> str:
    stops = ", ".join(f"rgb{tuple(int(c) for c in to_uint8(viridis(t, 0, 1)))}" for t in np.linspace(0, 1, 9))
    out = (f'<div style="font-size:12px"><span class="legend-label">{html.escape(label)}</span><div style="display:flex;align-items:center;gap:6px">'
           f'<span>{lo:.4g}</span><div style="flex:1;height:10px;background:linear-gradient(to right,{stops})"></div>'
           f'<span>{hi:.4g}</span></div>')
    if actions is not None:
        out += action_swatches(actions)
    return out + "</div>"


def action_swatches(actions: np.ndarray) -> str:
    swatches = "".join(
        f'<span style="display:inline-block;margin-right:8px"><span style="display:inline-block;width:10px;'
        f'height:10px;background:rgb{tuple(int(c) for c in to_uint8(col))}"></span> u = {a:g}</span>'
        for a, col in zip(actions.ravel(), action_colors(actions)))
    return f'<div style="margin-top:4px">greedy policy: {swatches}</div>'


def rollout_rows(run, ret, success, ttg, where: str, gamma_changed: bool) -> list[tuple[str, str, str]]:
    """The greedy rollout's readouts, saying where it starts and that returns under different γ do not compare."""
    return [
        ("rollout from", "readout-start", html.escape(where)),
        (f"return (γ = {run.config.gamma:g})", "readout-return", "–" if ret is None else svg.number(ret, 6)),
        ("success", "readout-success", "–" if success is None else ("yes" if success else "no")),
        ("time to goal", "readout-ttg", "–" if ttg is None else f"{ttg:.2f} s"),
    ] + ([("", "readout-gamma-note", "γ changed: a return is discounted by its own γ, so returns under different "
           "γ are not comparable; compare success and time to goal")] if gamma_changed else [])


def state_text(names, x) -> str:
    return ", ".join(f"{n} = {svg.number(float(v), 3)}" for n, v in zip(names, x))


CAPTION_Y = -0.72  # a caption sits under the front edge of what it names (and under that object's axis caption)


class View:
    scene_box = ((-2.0, -0.85, 0.0), (2.0, 0.65, 1.05))  # what the camera frames: plant, surface and map in a row
    elevation = sc.ELEVATION
    session_plots: tuple[str, ...] = ("delta", "return")  # which of the session's Plots this lesson shows
    finished_word = "converged"  # the state readout of a finished run
    caption_height = sc.CAPTION_HEIGHT

    def __init__(self, session):
        self.session = session
        self.client = session.client
        self.run = None
        self.drawn = "–"  # which run and iterate the scene shows, for the learner and the latency benchmark
        self.nodes = {}  # scene name → handle; adding a name again replaces the node
        self.gui = []
        self.captions: dict[str, tuple[str, tuple, str, float]] = {}  # scene name → (text, position, anchor, height)

    def put(self, handle):
        self.nodes[handle.name] = handle
        return handle

    def drop(self, name: str) -> None:
        if name in self.nodes:
            self.nodes.pop(name).remove()
        self.captions.pop(name, None)

    def caption(self, name: str, text: str, position, anchor: str = "top-center"):
        """A caption in the scene, remembered with its place and size (the page's layout check projects them)."""
        self.captions[name] = (text, tuple(float(v) for v in position), anchor, self.caption_height)
        return self.put(sc.caption(self.client.scene, name, text, position, anchor, self.caption_height))

    def map_captions(self, name: str, axes, low, high, origin) -> None:
        """The axes of a unit-square map or surface: names, ranges and units along its edges."""
        units = getattr(self.system, "state_units", ("",) * len(self.system.state_names))
        names = [self.system.state_names[i] for i in axes]
        for key, text, pos, anchor in sc.map_axis_captions(names, [units[i] for i in axes], low, high, origin):
            if key == "y" and name == "surface":
                pos = (pos[0], pos[1], sc.SURFACE_HEIGHT + 0.05)  # over the surface's back edge, not through it
            self.caption(f"/captions/{name}-axis-{key}", text, pos, anchor)

    def on_run(self, run) -> None:
        self.run = run

    def on_iterate(self, it) -> None:
        pass

    def frame(self, dt: float) -> None:
        pass

    def progress_rows(self, run) -> list[tuple[str, str, str]]:
        """(name, element id, value) rows saying how far the algorithm is."""
        last = run.last
        return [("iteration", "readout-k", str(last.k if last else 0)),
                ("δ, change per iteration", "readout-delta", svg.number(last.delta) if last else "–"),
                ("γ (discount)", "readout-gamma", f"{run.config.gamma:g}")]

    def evaluation_rows(self, run, gamma_changed: bool = False) -> list[tuple[str, str, str]]:
        """The greedy rollout's readouts, from the lesson's start (the run's own evaluation)."""
        if not run.exp.is_control:
            return []
        ev = (run.summary or {}).get("evaluation") or {}
        ro = run.rollout
        ret = ev.get("return", ro.discounted_return if ro else None)
        success = ev.get("success", ro.success if ro else None)
        ttg = ev.get("time_to_goal_s", ro.time_to_goal_s if ro else None)
        where = f"{state_text(run.exp.system.state_names, run.config.evaluation.initial_state)} (the lesson's start)"
        return rollout_rows(run, ret, success, ttg, where, gamma_changed)

    def readout_rows(self) -> list[tuple[str, str, str]]:
        """Extra (name, element id, value) rows of the session's readout table."""
        return []

    def remove(self) -> None:
        """Remove the view's panel and scene nodes (a node goes with its parent: /target takes /target/ring)."""
        roots = [h for name, h in self.nodes.items() if not any(name.startswith(other + "/") for other in self.nodes)]
        for handle in [*self.gui, *roots]:
            try:
                handle.remove()
            except Exception:  # the client may be gone
                pass
        self.gui, self.nodes = [], {}


class AnimatedPlantView(View):
    """A plant animated by MuJoCo under the run's policy, from a start the learner picks; its trail on a map.

    The map shows two states, `map_axes` (the plant's `roa_axes`, else the first two); a slider sets each state's start.

    Subclasses add their own controls to the View folder (`_view_controls`), say what policy
    drives the plant (`policy_of`), and draw their maps (`_draw_surfaces`); the trail goes on the map at trail_origin.
    """

    trail_origin = sc.POLICY_ORIGIN
    loop_animation = True  # start again from the start sliders after the rollout's duration

    def __init__(self, session, lesson, config):
        super().__init__(session)
        self.system = SYSTEMS[config.system]()
        self.map_axes = list(getattr(self.system, "roa_axes", (0, 1)))
        self.low, self.high = self.system.x_low[self.map_axes], self.system.x_high[self.map_axes]
        self.shown_k = None
        self.drawn_at = self.first_drawn_at = self.trail_at = 0.0
        self.animate = session.animate_default
        self.anim_speed = 1.0
        self.start = np.array(config.evaluation.initial_state, float)
        self.trajectory: deque[np.ndarray] = deque(maxlen=sc.TRAIL + 1)  # the trail drawn, nothing more
        self._start_rollout = self._start_rollout_key = None
        gui = self.client.gui
        post = session.post
        with gui.add_folder("View", order=ORDER["View"]) as folder:
            self.gui.append(folder)
            self._view_controls(gui)
            self.animate_box = gui.add_checkbox("animate plant", self.animate, hint="run the MuJoCo plant under the policy")
            self.speed_box = gui.add_dropdown("animation speed", options=["0.25×", "0.5×", "1×", "2×", "5×", "20×"], initial_value="1×")
            # each start slider spans the state box's width centred on the equilibrium (the acrobot's top is at π)
            center = getattr(self.system, "upright", np.zeros(len(self.start)))
            half = (self.system.x_high - self.system.x_low) / 2
            units = getattr(self.system, "state_units", ("",) * len(self.start))
            self.start_sliders = [
                gui.add_slider(f"start {name}", min=float(center[i] - half[i]), max=float(center[i] + half[i]),
                               step=0.001 if units[i] == "rad" else 0.01 if half[i] < 10 else 0.1,
                               initial_value=float(self.start[i]), hint="initial state of the animation")
                for i, name in enumerate(self.system.state_names)]
            self.restart_button = gui.add_button("restart animation")
        guard = session.guard
        guard.on_update(self.animate_box, lambda e: post(lambda: setattr(self, "animate", bool(e.target.value))))
        guard.on_update(self.speed_box, lambda e: post(lambda: setattr(self, "anim_speed", float(e.target.value[:-1]))))
        for slider in self.start_sliders:
            guard.on_update(slider, lambda _: post(self._restart_from_sliders))
        guard.on_update(self.restart_button, lambda _: post(self._restart_animation))
        s = self.client.scene
        self.sim = MujocoPlant(self.system.name, self.system.dt) if self.system.name in BINDINGS else None
        if self.sim is not None:
            self.plant = sc.PlantView(s, self.sim.model, scale=getattr(self.system, "scene_scale", 10.0),
                                      follow=getattr(self.system, "scene_follow", None))
            self.put(self.plant.root)
        self.caption("/captions/plant", f"MuJoCo {self.system.name.replace('_', ' ')}", (sc.PLANT_ORIGIN[0], CAPTION_Y, 0))
        self._restart_animation()

    def _view_controls(self, gui) -> None:
        pass

    def policy_of(self, run):
        raise NotImplementedError

    def start_rollout(self, run):
        """The greedy rollout from the View's start (what the animated plant does), None when that is the lesson's
        start. Recomputed when the start changes and once more when the run ends (not for every iterate)."""
        if run.last is None or np.allclose(self.start, run.config.evaluation.initial_state):
            return None
        key = (id(run), tuple(self.start), run.stopped)
        if self._start_rollout_key != key:
            self._start_rollout = run.exp.evaluate_iterate(run.last, x0=self.start)
            self._start_rollout_key = key
        return self._start_rollout

    def evaluation_rows(self, run, gamma_changed: bool = False) -> list[tuple[str, str, str]]:
        ro = self.start_rollout(run)
        if ro is None:
            return super().evaluation_rows(run, gamma_changed)
        where = f"{state_text(self.system.state_names, self.start)} (your start, under View)"
        return rollout_rows(run, ro.discounted_return, ro.success, ro.time_to_goal_s, where, gamma_changed)

    def _draw_surfaces(self, run) -> None:
        raise NotImplementedError

    def on_run(self, run) -> None:
        super().on_run(run)
        self.shown_k = None
        self._restart_animation()

    def _invalidate(self) -> None:
        self.shown_k = None

    def _restart_from_sliders(self) -> None:
        self.start = np.array([slider.value for slider in self.start_sliders], float)
        self._restart_animation()

    def _restart_animation(self) -> None:
        self.trajectory = deque([self.start.copy()], maxlen=sc.TRAIL + 1)
        self.t_anim = 0.0
        if self.sim is not None:
            self.sim.set_state(self.start)
            self.plant.update(self.sim.data)

    # -- drawing --------------------------------------------------------------------
    def frame(self, dt: float) -> None:
        run = self.run
        if run is None or run.last is None:
            return
        now = time.monotonic()
        new_run = self.shown_k is None or self.shown_k[1] != id(run)
        if self.shown_k != (run.last.k, id(run)) and (new_run or run.stopped or now - self.drawn_at >= SURFACE_PERIOD_S):
            self._draw_surfaces(run)
            self.shown_k, self.drawn_at = (run.last.k, id(run)), now
            if new_run:
                self.first_drawn_at = now
        if self.animate:
            self._step_plant(run, dt)

    def _step_plant(self, run, dt: float) -> None:
        if self.sim is None:
            return
        policy = self.policy_of(run)
        steps = min(int(round(dt * self.anim_speed / self.system.dt)), 100)
        for _ in range(steps):
            x = self.sim.state()
            self.sim.step(policy(x[None])[0])
            self.trajectory.append(self.sim.state())
        self.t_anim += steps * self.system.dt
        if self.loop_animation and self.t_anim > run.exp.config.evaluation.duration_s + 1.0:
            self._restart_animation()
        self.plant.update(self.sim.data)
        if time.monotonic() - self.trail_at >= SURFACE_PERIOD_S:
            self._draw_trajectory()
            self.trail_at = time.monotonic()

    def _draw_trajectory(self) -> None:
        """The last TRAIL states on the policy map: a fixed number of segments, updated in place."""
        states = np.array(self.trajectory)[:, self.map_axes]
        units = getattr(self.system, "state_units", ())
        center = (self.low + self.high) / 2
        for j, axis in enumerate(self.map_axes):  # an angle is drawn at its turn nearest to the map's centre
            if axis < len(units) and units[axis] == "rad":
                states[:, j] = center[j] + (states[:, j] - center[j] + np.pi) % (2 * np.pi) - np.pi
        traj = sc.normalize(states, self.low, self.high)
        if len(traj) < 2:
            return
        seg = np.stack([traj[:-1], traj[1:]], axis=1)
        seg[np.abs(np.diff(traj[:, 0])) > 0.5] = seg[-1]  # angle wrap: do not draw across the map
        seg = np.concatenate([np.repeat(seg[:1], sc.TRAIL - len(seg), axis=0), seg])  # pad to TRAIL
        pts = np.concatenate([seg, np.full(seg.shape[:2] + (1,), 0.006)], axis=2).astype(np.float32)
        if "/policy/trajectory" in self.nodes:
            self.nodes["/policy/trajectory"].points = pts
        else:
            self.put(self.client.scene.add_line_segments(
                "/policy/trajectory", pts, colors=(255, 200, 0), thickness=3, thickness_units="screen",
                position=self.trail_origin))


class StateSpaceView(AnimatedPlantView):
    """MuJoCo animation, the V or Q(·, u) surface and the greedy policy map with the live trajectory; over the
    state space of a 2-D plant, over a 2-D slice (chosen in the page) of a larger one."""

    cut: Slice | None = None  # the slice drawn, for plants of more than 2 states

    def __init__(self, session, lesson, config):
        super().__init__(session, lesson, config)
        if config.algorithm.name == "lspi":  # policy iteration: how many greedy actions the last step changed
            self.session_plots = (*self.session_plots, "changes")
        self._label_surface()
        self.caption("/captions/policy", "greedy policy", (sc.POLICY_ORIGIN[0], CAPTION_Y, 0))

    def _view_controls(self, gui) -> None:
        self.surface_choice = gui.add_dropdown("surface", options=["V = max_u Q"], initial_value="V = max_u Q",
                                               hint="what the 3D surface shows")
        self.show_centers = gui.add_checkbox("basis centers", False, hint="show the basis centers on the policy map")
        self.legend = gui.add_html("")
        self.session.guard.on_update(self.surface_choice, lambda _: self.session.post(self._invalidate))
        self.session.guard.on_update(self.show_centers, lambda _: self.session.post(self._invalidate))
        names = list(self.system.state_names)
        if len(names) > 2:  # a plant of more states: the surface and the map show a 2-D slice
            axes = getattr(self.system, "roa_axes", (0, 1))
            values = getattr(self.system, "upright", np.zeros(len(names)))
            self.cut = Slice(tuple(axes), tuple(float(v) for v in values))
            self.slice_x = gui.add_dropdown("slice: right", options=names, initial_value=names[axes[0]],
                                            hint="the state along the maps' horizontal axis")
            self.slice_y = gui.add_dropdown("slice: up", options=names, initial_value=names[axes[1]],
                                            hint="the state along the maps' vertical axis")
            lo, hi = self.system.x_low, self.system.x_high
            self.slice_values = [gui.add_slider(f"slice {name}", min=float(lo[i]), max=float(hi[i]),
                                                step=float((hi[i] - lo[i]) / 200), initial_value=float(values[i]),
                                                hint="the value of this state on the slice (when it is not an axis)")
                                 for i, name in enumerate(names)]
            for handle in (self.slice_x, self.slice_y, *self.slice_values):
                self.session.guard.on_update(handle, lambda _: self.session.post(self._set_slice))

    surface_name = "V = max_u Q"

    def _label_surface(self) -> None:
        where = "" if self.cut is None else " on a slice"
        self.caption("/captions/surface", f"{self.surface_name}{where}", (sc.SURFACE_ORIGIN[0], CAPTION_Y, 0))
        self.map_captions("surface", self.map_axes, self.low, self.high, sc.SURFACE_ORIGIN)
        self.map_captions("policy", self.map_axes, self.low, self.high, sc.POLICY_ORIGIN)

    def _set_slice(self) -> None:
        names = list(self.system.state_names)
        i, j = names.index(self.slice_x.value), names.index(self.slice_y.value)
        if i == j:
            return  # two different states are needed; wait for the other dropdown
        self.cut = Slice((i, j), tuple(float(h.value) for h in self.slice_values))
        self.map_axes = [i, j]
        self.low, self.high = self.system.x_low[self.map_axes], self.system.x_high[self.map_axes]
        self.trajectory = deque([self.trajectory[-1]], maxlen=sc.TRAIL + 1)
        self._label_surface()
        self._invalidate()

    def policy_of(self, run):
        return run.exp.q_function(run.last.theta).policy

    def progress_rows(self, run) -> list[tuple[str, str, str]]:
        rows = super().progress_rows(run)
        if run.last is not None and "policy_changes" in run.last.diagnostics:
            rows.append(("greedy actions changed", "readout-policy-changes",
                         f"{run.last.diagnostics['policy_changes']:,} of {run.config.samples:,} samples"))
        return rows

    def on_run(self, run) -> None:
        super().on_run(run)
        if not hasattr(self, "surface_choice"):  # a subclass without Q(·, u) surfaces
            return
        options = self.surface_options(run)
        if list(self.surface_choice.options) != options:
            self.surface_choice.options = options

    def surface_options(self, run) -> list[str]:
        return ["V = max_u Q"] + [f"Q(x, u = {a:g})" for a in run.exp.problem.actions.ravel()]

    def _draw_surfaces(self, run) -> None:
        exp = run.exp
        q = exp.q_on_plot_grid(run.last.theta, self.cut)
        choice = self.surface_choice.value
        values = q.max(axis=2) if choice.startswith("V") else q[..., self.surface_choice.options.index(choice) - 1]
        lo, hi = float(values.min()), float(values.max())
        s = self.client.scene
        mesh = sc.surface_mesh(values, lo, hi)
        img = sc.policy_image(q.argmax(axis=2), exp.problem.actions)
        # New nodes under the same names: measured faster in the browser than updating glb_data/image in place.
        self.put(s.add_mesh_trimesh("/surface", mesh, position=sc.SURFACE_ORIGIN))
        self.put(s.add_image("/policy/map", img, render_width=1.0, render_height=1.0, position=sc.POLICY_ORIGIN))
        if self.show_centers.value and hasattr(exp.basis, "centers") and self.cut is None:
            pts = np.column_stack([sc.normalize(exp.basis.centers, self.low, self.high), np.full(len(exp.basis.centers), 0.004)])
            self.put(s.add_point_cloud("/policy/centers", pts, colors=(20, 20, 20), point_size=0.012,
                                                point_shape="circle", position=sc.POLICY_ORIGIN))
        else:
            self.drop("/policy/centers")
        self.legend.content = legend_html(lo, hi, exp.problem.actions, choice)
        self.drawn = f"run {run.recording.parent.name.rsplit('-', 1)[-1]} · iteration {run.last.k}"


class CleaningRobotView(View):
    """The lecture's Q table, one row per iteration, and the robot walking its greedy policy on 6 cells."""

    scene_box = ((-3.0, -0.65, 0.0), (3.0, 0.5, 0.7))
    session_plots = ("delta",)
    caption_height = 0.1

    def __init__(self, session, lesson, config):
        super().__init__(session)
        gui = self.client.gui
        with gui.add_folder("Q table", order=ORDER["lesson"]) as folder:
            self.gui.append(folder)
            self.table = gui.add_html("")
        s = self.client.scene
        for i in range(6):
            color = (120, 200, 120) if i == 5 else (120, 160, 220) if i == 0 else (210, 210, 210)
            self.put(s.add_box(f"/robot/cell{i}", color=color, dimensions=(0.9, 0.9, 0.05), position=(i - 2.5, 0, 0)))
            self.caption(f"/captions/cell{i}", f"x = {i}" + (" (goal)" if i == 5 else " (dock)" if i == 0 else ""),
                         (i - 2.5, -0.52, 0))
        self.robot = self.put(s.add_icosphere("/robot/body", radius=0.25, color=(230, 120, 40), position=(0, 0, 0.35)))
        self.caption("/captions/robot", "arrows: the greedy action of Q_ℓ in each cell", (0, -0.85, 0))
        self.thetas = []
        self.start = float(config.evaluation.initial_state[0])
        self.x, self.t_step = self.start, 0.0

    def on_run(self, run) -> None:
        super().on_run(run)
        self.thetas = [np.zeros((6, 2))]
        self.x = self.start
        self._draw_table()
        self._draw_arrows(self.thetas[0])

    def on_iterate(self, it) -> None:
        self.thetas.append(it.theta)
        self._draw_table()
        self._draw_arrows(it.theta)

    def _draw_arrows(self, q: np.ndarray) -> None:
        """The greedy action in each interior cell as an arrow (ties point both ways); none in the terminal cells."""
        segments = []
        for x in range(1, 5):
            c = x - 2.5
            for direction in (-1, 1):
                if q[x, int(direction > 0)] >= q[x, int(direction < 0)]:
                    tip = c + 0.32 * direction
                    segments += [[(c - 0.25 * direction, 0, 0.04), (tip, 0, 0.04)],
                                 [(tip, 0, 0.04), (tip - 0.12 * direction, 0.1, 0.04)],
                                 [(tip, 0, 0.04), (tip - 0.12 * direction, -0.1, 0.04)]]
        self.put(self.client.scene.add_line_segments("/robot/policy", np.array(segments, np.float32), colors=(30, 30, 30),
                                                     thickness=4, thickness_units="screen"))

    def _draw_table(self) -> None:
        rows = "".join(
            f"<tr><td>{ell}</td>" + "".join(f"<td>{q[x, 0]:.4g}; {q[x, 1]:.4g}</td>" for x in range(6)) + "</tr>"
            for ell, q in enumerate(self.thetas))
        head = "<tr><th>ℓ</th>" + "".join(f"<th>x={x}</th>" for x in range(6)) + "</tr>"
        if self.run is not None:
            self.drawn = f"run {self.run.recording.parent.name.rsplit('-', 1)[-1]} · iteration {len(self.thetas) - 1}"
        self.table.content = (f'<div style="font-size:11px">Q<sub>ℓ</sub>(x, left); Q<sub>ℓ</sub>(x, right)'
                              f'<table id="q-table" style="border-collapse:collapse" cellpadding="3">{head}{rows}</table></div>')

    def frame(self, dt: float) -> None:
        if self.run is None or self.run.last is None or not self.session.animate_default:
            return
        self.t_step += dt
        if self.t_step < 0.5:
            return
        self.t_step = 0.0
        q = self.run.exp.q_function(self.run.last.theta)
        if self.x in (0.0, 5.0):
            self.x = self.start
        else:
            self.x = float(self.run.exp.system.step(np.array([[self.x]]), q.policy(np.array([[self.x]])))[0, 0])
        self.robot.position = (self.x - 2.5, 0, 0.35)


class ApproximationView(View):
    """The true function and each approximator's fit, side by side, with the validation MSE of each."""

    scene_box = ((-3.8, -0.85, 0.0), (3.8, 0.55, 0.55))
    session_plots = ()
    finished_word = "done"
    caption_height = 0.1

    def progress_rows(self, run) -> list[tuple[str, str, str]]:
        compared = run.config.algorithm.compare
        return [("approximators fitted", "readout-k", f"{len(run.history)} of {len(compared)}")]

    def __init__(self, session, lesson, config):
        super().__init__(session)
        with self.client.gui.add_folder("Validation error", order=ORDER["lesson"]) as folder:
            self.gui.append(folder)
            self.table = self.client.gui.add_html("")
        self.rows = []

    def on_run(self, run) -> None:
        super().on_run(run)
        exp = run.exp
        truth = exp.system(exp.validation_points).reshape(exp.validation_shape)
        self.lo, self.hi = float(truth.min()), float(truth.max())
        for name in list(self.nodes):
            self.drop(name)
        self.rows = []
        self._add_surface(0, "true f", truth, None)
        self._draw_table()

    def _add_surface(self, i: int, label: str, values: np.ndarray, mse: float | None) -> None:
        s = self.client.scene
        x = (i - 2.5) * 1.25
        clipped = np.clip(values, self.lo, self.hi)
        self.put(s.add_mesh_trimesh(f"/fits/{i}", sc.surface_mesh(clipped, self.lo, self.hi), position=(x, 0, 0)))
        self.caption(f"/captions/fits/{i}", label, (x, -0.6, 0))
        if mse is not None:
            self.caption(f"/captions/fits/{i}-mse", f"MSE {svg.number(mse, 3)}", (x, -0.6 - 1.5 * self.caption_height, 0))

    def on_iterate(self, it) -> None:
        exp = self.run.exp
        self._add_surface(it.k, it.label, it.values.reshape(exp.validation_shape), it.delta)
        self.rows.append((it.label, it.delta, it.diagnostics["training_mse"]))
        self._draw_table()
        self.drawn = f"run {self.run.recording.parent.name.rsplit('-', 1)[-1]} · {len(self.rows)} fitted"

    def _draw_table(self) -> None:
        rows = "".join(f"<tr><td>{html.escape(n)}</td><td>{v:.4g}</td><td>{t:.4g}</td></tr>" for n, v, t in self.rows)
        self.table.content = ('<table id="mse-table" style="font-size:12px"><tr><th>approximator</th>'
                              f'<th>validation MSE</th><th>training MSE</th></tr>{rows}</table>')


class AcrobotDesignView(StateSpaceView):
    """The reward-design lesson: the acrobot's Q on a slice, MuJoCo under the greedy policy, and a table of every
    design this tab has tried: when the tip first got above the line and how long it stayed there.

    The classical baseline (algorithm energy_swing_up) is shown in the same places: the energy E − E_top as the
    surface, its torque as the map, MuJoCo under it with its stronger motor, and its own row in the table."""

    def __init__(self, session, lesson, config):
        self.baseline = config.algorithm.name == "energy_swing_up"
        super().__init__(session, lesson, config)
        with self.client.gui.add_folder("Designs tried", order=ORDER["lesson"] + 800) as folder:
            self.gui.append(folder)
            self.table = self.client.gui.add_html("")
        self.tried: dict[tuple, tuple] = {}
        self.recorded = set()

    @property
    def surface_name(self) -> str:
        return "E − E_top" if self.baseline else "V = max_u Q"

    def evaluation_rows(self, run, gamma_changed: bool = False) -> list[tuple[str, str, str]]:
        """Where the rollout starts and its return; the lesson's measure of success is above the line (readout_rows)."""
        return [r for r in super().evaluation_rows(run, gamma_changed) if r[1] not in ("readout-success", "readout-ttg")]

    def on_run(self, run) -> None:
        self.baseline = run.config.algorithm.name == "energy_swing_up"
        self.system = run.exp.system  # the baseline's plant has a stronger motor
        if self.sim is not None:
            self.sim.set_input_limits(self.system.u_low, self.system.u_high)
        super().on_run(run)
        self._label_surface()
        self.caption("/captions/policy", "energy + LQR: τ(x)" if self.baseline else "greedy policy",
                     (sc.POLICY_ORIGIN[0], CAPTION_Y, 0))

    def surface_options(self, run) -> list[str]:
        return [self.surface_name] if self.baseline else super().surface_options(run)

    def policy_of(self, run):
        return run.exp.controller(run.last) if self.baseline else super().policy_of(run)

    def _draw_surfaces(self, run) -> None:
        if not self.baseline:
            return super()._draw_surfaces(run)
        energy, tau = run.exp.energy_and_torque(run.last, self.cut)
        lo, hi = float(energy.min()), float(energy.max())
        tau_max = float(run.exp.system.max_torque)
        s = self.client.scene
        self.put(s.add_mesh_trimesh("/surface", sc.surface_mesh(energy, lo, hi), position=sc.SURFACE_ORIGIN))
        img = to_uint8(viridis(np.ascontiguousarray(tau.T[::-1]), -tau_max, tau_max))
        self.put(s.add_image("/policy/map", img, render_width=1.0, render_height=1.0, position=sc.POLICY_ORIGIN))
        self.drop("/policy/centers")
        self.legend.content = (legend_html(lo, hi, None, "E − E_top, J") + legend_html(-tau_max, tau_max, None, "τ, N m")
                               + '<div style="font-size:12px">the LQR acts where (x − x_up)ᵀP(x − x_up) &lt; '
                               f'{run.config.swing_up.catch:g}; elsewhere energy pumping with the elbow held by PFL</div>')
        self.drawn = f"run {run.recording.parent.name.rsplit('-', 1)[-1]} · iteration {run.last.k}"

    def frame(self, dt: float) -> None:
        super().frame(dt)
        run = self.run
        if run is None or run.summary is None or id(run) in self.recorded or "above_the_line" not in run.summary:
            return
        self.recorded.add(id(run))
        c, s = run.config, run.summary
        if "swing_up" in s:
            sw = s["swing_up"]
            key = ("energy + LQR", sw["max_torque"], sw["k_p"], sw["k_d"], sw["k_e"], sw["catch"])
            method = (f"energy + LQR (Spong), |τ| ≤ {sw['max_torque']:g} N m", "–", "–", "–",
                      "never" if sw["caught_at_s"] is None else f"{sw['caught_at_s']:.1f} s")
        else:
            key = (c.reward.type, c.gamma, tuple(c.approximator.grid))
            method = (c.reward.type, f"{c.gamma:g}", "×".join(map(str, c.approximator.grid)), str(s["iterations"]), "–")
        a = s["above_the_line"]
        self.tried[key] = (method, a["first_above_s"], a["time_above_fraction"])
        self._draw_table(key)

    def _draw_table(self, current) -> None:
        rows = []
        for key, ((method, gamma, grid, sweeps, held), first, above) in sorted(self.tried.items(), key=lambda kv: -kv[1][2]):
            style = ' style="font-weight:bold"' if key == current else ""
            cells = (method, gamma, grid, "never" if first is None else f"{first:.1f} s", f"{100 * above:.1f} %", held,
                     sweeps)
            rows.append(f"<tr{style}>" + "".join(f"<td>{html.escape(c)}</td>" for c in cells) + "</tr>")
        head = "".join(f"<th>{h}</th>" for h in ("design", "γ", "grid", "first above the line", "time above",
                                                 "LQR holds from", "sweeps"))
        self.table.content = f'<table id="design-table" style="font-size:11px" cellpadding="2"><tr>{head}</tr>{"".join(rows)}</table>'

    def readout_rows(self) -> list[tuple[str, str, str]]:
        s = self.run.summary if self.run is not None else None
        if not s or "above_the_line" not in s:
            return []
        a = s["above_the_line"]
        first = "never" if a["first_above_s"] is None else f"{a['first_above_s']:.1f} s"
        rows = [("first above the line", "readout-first-above", first),
                ("time above the line", "readout-time-above", f"{100 * a['time_above_fraction']:.1f} %")]
        if "swing_up" in s:
            caught = s["swing_up"]["caught_at_s"]
            rows.append(("LQR holds from", "readout-caught", "never" if caught is None else f"{caught:.1f} s"))
        return rows


def view_for(session, lesson, config) -> View:
    if config.is_lqr:
        from lab.ui.lqr_views import lqr_view_for

        return lqr_view_for(session, lesson, config)
    if config.is_online:
        from lab.ui.online_views import ActorCriticView, OnlineView

        return (ActorCriticView if config.algorithm.name == "actor_critic" else OnlineView)(session, lesson, config)
    if config.algorithm.name == "function_approximation":
        return ApproximationView(session, lesson, config)
    if config.system == "cleaning_robot":
        return CleaningRobotView(session, lesson, config)
    if config.system == "acrobot":
        return AcrobotDesignView(session, lesson, config)
    return StateSpaceView(session, lesson, config)
