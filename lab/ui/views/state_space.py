"""The Q-function lessons' view: MuJoCo, the V or Q(·, u) surface and the greedy policy map."""


import numpy as np

from lab.experiments import Slice, default_slice
from lab.ui import scene as sc
from lab.ui.views.base import CAPTION_Y, ORDER, AnimatedPlantView
from lab.ui.views.exact_panel import ExactReferencePanel
from lab.ui.views.html import legend_html
from lab.ui.views.timeline import Timeline

ERROR_SURFACE, ERROR_COLOURED = "|V̂ − V*| (error to the exact V*)", "V̂ coloured by |V̂ − V*|"
PINNED_SURFACE = "V̂ − V̂ of the pinned run"
MARK_NOTHING, MARK_EXACT, MARK_PINNED = "nothing", "greedy ≠ exact", "greedy ≠ pinned run"


class StateSpaceView(AnimatedPlantView):
    """MuJoCo animation, the V or Q(·, u) surface and the greedy policy map with the live trajectory; over the
    state space of a 2-D plant, over a 2-D slice (chosen in the page) of a larger one."""

    cut: Slice | None = None  # the slice drawn, for plants of more than 2 states
    q_surfaces = True  # the surface dropdown offers V and each Q(·, u) (not so for actor-critic)
    extras: tuple[str, ...] = ("exact_reference",)  # with evaluation.reference: V*, h* and ε from the run's worker

    def __init__(self, session, lesson, config):
        super().__init__(session, lesson, config)
        self.exact = ExactReferencePanel(self.client.gui, ORDER["lesson"] + 700, session.guard,
                                         lambda: self.session.post(self._consistency))
        self.gui.append(self.exact.folder)
        self._label_surface()
        self.caption("/captions/policy", "greedy policy", (sc.POLICY_ORIGIN[0], CAPTION_Y, 0))

    def _view_controls(self, gui) -> None:
        self.surface_choice = gui.add_dropdown("surface", options=["V = max_u Q"], initial_value="V = max_u Q",
                                               hint="what the 3D surface shows")
        self.show_centers = gui.add_checkbox("basis centers", False, hint="show the basis centers on the policy map")
        self.mark_choice = gui.add_dropdown("mark on the map", options=[MARK_NOTHING], initial_value=MARK_NOTHING,
                                            hint="darken the policy map where the greedy action differs from the "
                                                 "exact Q*'s (compare with the exact Q*) or the pinned run's")
        self.legend = gui.add_html("")
        for handle in (self.show_centers, self.mark_choice):
            self.session.guard.on_update(handle, lambda _: self.session.post(self._invalidate))
        self.session.guard.on_update(self.surface_choice, lambda _: self.session.post(self._surface_chosen))
        self.timeline = Timeline(gui, self.session.guard, lambda: self.session.post(self._recalled))
        self._pinned_maps: tuple | None = None  # (key, V, h) of the pinned run on this view's plot grid
        names = list(self.system.state_names)
        if len(names) > 2:  # a plant of more states: the surface and the map show a 2-D slice
            self.cut = default_slice(self.system)
            axes, values = self.cut.axes, self.cut.values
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

    @property
    def surface_name(self) -> str:
        choice = self.surface_choice.value if hasattr(self, "surface_choice") else "V = max_u Q"
        return {ERROR_COLOURED: "V, colour |V̂ − V*|", ERROR_SURFACE: "|V̂ − V*|",
                PINNED_SURFACE: "V̂ − V̂ pinned"}.get(choice, "V = max_u Q")

    def _label_surface(self) -> None:
        where = "" if self.cut is None else " on a slice"
        self.caption("/captions/surface", f"{self.surface_name}{where}", (sc.SURFACE_ORIGIN[0], CAPTION_Y, 0))
        m = self.plant_scene
        self.map_captions("surface", m.map_axes, m.low, m.high, sc.SURFACE_ORIGIN)
        self.map_captions("policy", m.map_axes, m.low, m.high, sc.POLICY_ORIGIN)

    def _surface_chosen(self) -> None:
        self._label_surface()
        self._invalidate()

    def _set_slice(self) -> None:
        names = list(self.system.state_names)
        i, j = names.index(self.slice_x.value), names.index(self.slice_y.value)
        if i == j:
            return  # two different states are needed; wait for the other dropdown
        self.cut = Slice((i, j), tuple(float(h.value) for h in self.slice_values))
        self.plant_scene.set_map([i, j], self.system.x_low[[i, j]], self.system.x_high[[i, j]])
        self._label_surface()
        self._invalidate()

    def policy_of(self, run):
        return run.exp.q_function(self.shown_iterate(run).theta).policy

    def progress_rows(self, run) -> list[tuple[str, str, str]]:
        rows = super().progress_rows(run)
        if run.last is not None and "policy_changes" in run.last.diagnostics:
            rows.append(("greedy actions changed", "readout-policy-changes",
                         f"{run.last.diagnostics['policy_changes']:,} of {run.config.samples:,} samples"))
        return rows

    @property
    def exact_reference(self) -> dict | None:
        """The exact Q*'s maps and bounds for this run (lab/experiments/exact.py), when it compares with it."""
        return None if self.run is None else self.run.extras.get("exact_reference")

    def shown_iterate(self, run):
        return self.timeline.shown(run)

    def _consistency(self) -> None:
        """The learner asked for the error against N: the lesson's run on a sequence of grids, as a worker's job."""
        from lab.experiments import consistency

        if self.run is None or self.exact_reference is None:
            return
        config, panel, post = self.run.config, self.exact, self.session.post
        grids = consistency.consistency_grids(config)
        panel.consistency_started(grids)
        self.session.executor.call(consistency.consistency, (config, grids),
                                   lambda done: post(lambda: panel.consistency_done(done.result, done.error)))

    def _recalled(self) -> None:
        """The learner dragged the timeline: draw that iterate, and animate the plant under its policy anew."""
        self.plant_scene.restart()
        self._invalidate()

    def frame(self, dt: float) -> None:
        if self.run is not None:
            self.timeline.update(self.run)
        super().frame(dt)
        if self.run is not None:
            self.timeline.describe(self.run)
        self.exact.update(self.run, self.pinned)

    def on_run(self, run) -> None:
        self.timeline.restart()
        super().on_run(run)
        self._update_choices()

    def on_pinned(self, pinned) -> None:
        self._pinned_maps = None
        self._update_choices()
        self._invalidate()

    @property
    def pinned(self):
        """The session's pinned run, when this view can compare with it (a Q-function of the same plant)."""
        p = self.session.pinned
        if p is None or p is self.run or p.config.system != self.config.system or p.last is None \
                or p.exp.is_actor_critic or p.last.theta is None:
            return None
        return p

    def _update_choices(self) -> None:
        if not self.q_surfaces or self.run is None:
            return
        options = self.surface_options(self.run)
        if list(self.surface_choice.options) != options:
            self.surface_choice.options = options
        marks = [MARK_NOTHING] + ([MARK_EXACT] if self.exact_reference is not None else []) \
            + ([MARK_PINNED] if self.pinned is not None else [])
        if list(self.mark_choice.options) != marks:
            self.mark_choice.options = marks

    def pinned_maps(self, run) -> tuple[np.ndarray, np.ndarray]:
        """The pinned run's V̂ and greedy action on this run's plot grid (or slice), computed once per pin."""
        pinned = self.pinned
        key = (id(pinned), id(run), self.cut)
        if self._pinned_maps is None or self._pinned_maps[0] != key:
            exp = run.exp
            if len(exp.system.x_low) == 2:
                shape, points = exp.plot_grid.shape, exp.plot_grid.centers
            else:
                from lab.experiments import slice_grid

                grid, points = slice_grid(exp.system, self.cut or exp.default_slice)
                shape = grid.shape
            q = pinned.exp.q_at(pinned.last.theta, points).reshape(*shape, -1)
            self._pinned_maps = (key, q.max(axis=2), q.argmax(axis=2))
        return self._pinned_maps[1], self._pinned_maps[2]

    def surface_options(self, run) -> list[str]:
        exact = [ERROR_COLOURED, ERROR_SURFACE] if run.extras.get("exact_reference") is not None else []
        pinned = [PINNED_SURFACE] if self.pinned is not None else []
        return ["V = max_u Q", *exact, *pinned] + [f"Q(x, u = {a:g})" for a in run.exp.problem.actions.ravel()]

    def _draw_surfaces(self, run) -> None:
        exp = run.exp
        shown = self.shown_iterate(run)
        q = exp.q_on_plot_grid(shown.theta, self.cut)
        choice, ref, pinned = self.surface_choice.value, self.exact_reference, self.pinned
        if (ref is None and choice in (ERROR_SURFACE, ERROR_COLOURED)) or (pinned is None and choice == PINNED_SURFACE):
            choice = "V = max_u Q"
        error = None if ref is None else np.abs(q.max(axis=2) - ref["V"])
        if choice == ERROR_SURFACE:
            values = error
        elif choice == PINNED_SURFACE:
            values = q.max(axis=2) - self.pinned_maps(run)[0]
        elif choice.startswith("V"):
            values = q.max(axis=2)
        else:
            values = q[..., self.surface_choice.options.index(choice) - 1]
        lo, hi = float(values.min()), float(values.max())
        s = self.client.scene
        if choice == ERROR_COLOURED:
            mesh = sc.surface_mesh(values, lo, hi, colors=error, colors_range=(0.0, float(error.max())))
        else:
            mesh = sc.surface_mesh(values, lo, hi)
        mark, differs = self.mark_choice.value, None
        if mark == MARK_EXACT and ref is not None:
            differs = q.argmax(axis=2) != ref["h"]
        elif mark == MARK_PINNED and pinned is not None:
            differs = q.argmax(axis=2) != self.pinned_maps(run)[1]
        img = sc.policy_image(q.argmax(axis=2), exp.problem.actions, marked=differs)
        # New nodes under the same names: measured faster in the browser than updating glb_data/image in place.
        self.put(s.add_mesh_trimesh("/surface", mesh, position=sc.SURFACE_ORIGIN))
        self.put(s.add_image("/policy/map", img, render_width=1.0, render_height=1.0, position=sc.POLICY_ORIGIN))
        if self.show_centers.value and exp.basis.centers is not None and self.cut is None:
            pts = np.column_stack([sc.normalize(exp.basis.centers, self.plant_scene.low, self.plant_scene.high), np.full(len(exp.basis.centers), 0.004)])
            self.put(s.add_point_cloud("/policy/centers", pts, colors=(20, 20, 20), point_size=0.012,
                                                point_shape="circle", position=sc.POLICY_ORIGIN))
        else:
            self.drop("/policy/centers")
        if choice == ERROR_COLOURED:
            self.legend.content = legend_html(0.0, float(error.max()), exp.problem.actions, "colour: |V̂ − V*|")
        else:
            self.legend.content = legend_html(lo, hi, exp.problem.actions, choice)
        if differs is not None:
            other = "the exact one" if mark == MARK_EXACT else "the pinned run's"
            self.legend.content += (f'<div id="differs-note" style="font-size:12px">dark cells: the greedy action '
                                    f'differs from {other} ({100 * differs.mean():.0f} % of the map)</div>')
        self.drawn = f"run {run.recording.parent.name.rsplit('-', 1)[-1]} · iteration {shown.k}"
