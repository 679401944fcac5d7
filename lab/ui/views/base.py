"""Lesson views: what a lesson draws in the scene and in its own panel, given the session's run.

A view is built for one lesson and removed when the learner picks another. The session calls
`on_run(run)` when a run starts, `on_iterate(it)` for each iterate it receives (every one if the view says
`every_iterate`, else the last of each batch the worker computed), and `frame(dt)` about
20 times a second (inside `client.atomic()`); a view never runs the algorithm itself."""

import time

import numpy as np

from lab.charts import svg
from lab.systems import PLANTS
from lab.ui import scene as sc
from lab.ui.plots import chart_panel
from lab.ui.views.html import rollout_rows, state_text
from lab.ui.views.plant_scene import PlantScene

# The tab's top-level folders, in this order whatever the tab did before (viser's default order is a counter shared
# by every tab of the server, so a folder made later in a busy server would sort after a lesson's panels). A lesson's
# own folders take ORDER["lesson"] + 0 … 899.
ORDER = {"Run": 10, "Parameters": 20, "View": 30, "lesson": 100, "Plots": 1000}
SURFACE_PERIOD_S = 0.2  # while a run goes on, surfaces redraw at most 5 times a second; the plant at the frame rate


CAPTION_Y = -0.72  # a caption sits under the front edge of what it names (and under that object's axis caption)


class View:
    scene_box = ((-2.0, -0.85, 0.0), (2.0, 0.65, 1.05))  # what the camera frames: plant, surface and map in a row
    elevation = sc.ELEVATION
    session_plots: tuple[str, ...] = ("delta", "return")  # which of the session's Plots this lesson shows
    finished_word = "converged"  # the state readout of a finished run
    every_iterate = False  # the view draws each iterate's θ (else the worker sends the last of each batch)
    extras: tuple[str, ...] = ()  # what the worker evaluates once per run for the view (lab.experiments.EXTRAS)
    caption_height = sc.CAPTION_HEIGHT

    def __init__(self, session, lesson, config):
        self.session, self.lesson, self.config = session, lesson, config
        self.client = session.client
        self.run = None
        self.drawn = "–"  # which run and iterate the scene shows, for the learner and the latency benchmark
        self.nodes = {}  # scene name → handle; adding a name again replaces the node
        self.gui = []
        self.captions: dict[str, tuple[str, tuple, str, float]] = {}  # scene name → (text, position, anchor, height)
        self.system = PLANTS[config.system]()  # the plant drawn (the baseline's has a stronger motor)

    def put(self, handle):
        self.nodes[handle.name] = handle
        return handle

    def drop(self, name: str) -> None:
        if name in self.nodes:
            self.nodes.pop(name).remove()
        self.captions.pop(name, None)

    def chart_panel(self, title: str):
        """A panel docked at the window's left edge, for a lesson whose charts are what it teaches (it has no scene
        to speak of): `with self.chart_panel(title): …` puts its charts and tables there, wide (`WIDE_CHART`)."""
        panel = chart_panel(self.client.gui)
        self.gui.append(panel)
        return panel.add_tab(title)

    def caption(self, name: str, text: str, position, anchor: str = "top-center"):
        """A caption in the scene, remembered with its place and size (the page's layout check projects them)."""
        self.captions[name] = (text, tuple(float(v) for v in position), anchor, self.caption_height)
        return self.put(sc.caption(self.client.scene, name, text, position, anchor, self.caption_height))

    def map_captions(self, name: str, axes, low, high, origin) -> None:
        """The axes of a unit-square map or surface: names, ranges and units along its edges."""
        units = self.system.state_units
        names = [self.system.state_names[i] for i in axes]
        for key, text, pos, anchor in sc.map_axis_captions(names, [units[i] for i in axes], low, high, origin):
            if key == "y" and name == "surface":
                pos = (pos[0], pos[1], sc.SURFACE_HEIGHT + 0.05)  # over the surface's back edge, not through it
            self.caption(f"/captions/{name}-axis-{key}", text, pos, anchor)

    @property
    def framed_box(self) -> tuple[tuple, tuple]:
        """What the camera frames: the scene box and every caption in it (a caption is CHAR_WIDTH heights wide per
        character, `height` tall, at its anchor)."""
        low, high = np.array(self.scene_box[0], float), np.array(self.scene_box[1], float)
        for text, (x, y, z), anchor, height in self.captions.values():
            width = sc.CHAR_WIDTH * height * len(text)
            vertical, horizontal = anchor.split("-")
            left = {"left": x, "center": x - width / 2, "right": x - width}[horizontal]
            bottom = {"top": z - height, "center": z - height / 2, "bottom": z}[vertical]
            low = np.minimum(low, (left, y, bottom))
            high = np.maximum(high, (left + width, y, bottom + height))
        return tuple(low), tuple(high)

    def on_run(self, run) -> None:
        self.run, self.config = run, run.config

    def on_iterate(self, it) -> None:
        pass

    def frame(self, dt: float) -> None:
        pass

    def on_pinned(self, pinned) -> None:
        """The learner pinned a run (None: unpinned); a view that can compare with it redraws."""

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
    """A view with a plant scene (lab/ui/views/plant_scene.py): MuJoCo under the run's policy from a start the
    learner picks, its trail on a map, the rollout readouts from that start.

    Subclasses add their own controls to the View folder (`_view_controls`), say what policy drives the plant
    (`policy_of`) and draw their maps (`_draw_surfaces`); the trail goes on the map at `trail_origin`.
    """

    trail_origin = sc.POLICY_ORIGIN
    loop_animation = True  # start again from the start sliders after the rollout's duration

    def __init__(self, session, lesson, config):
        super().__init__(session, lesson, config)
        self.shown_k = None
        self.drawn_at = self.first_drawn_at = 0.0
        self._start_rollout = self._start_rollout_key = None
        gui = self.client.gui
        with gui.add_folder("View", order=ORDER["View"]) as folder:
            self.gui.append(folder)
            self._view_controls(gui)
            self.plant_scene = PlantScene(self, self.system, config.evaluation.initial_state, self.trail_origin,
                                          self.loop_animation, CAPTION_Y)

    @property
    def start(self) -> np.ndarray:
        """The animation's start, from the View folder's sliders."""
        return self.plant_scene.start

    def _view_controls(self, gui) -> None:
        pass

    def policy_of(self, run):
        raise NotImplementedError

    def shown_iterate(self, run):
        """The iterate the view draws: the run's last (a view with a timeline may recall an earlier one)."""
        return run.last

    def start_rollout(self, run):
        """The greedy rollout from the View's start (what the animated plant does), None when that is the lesson's
        start. Recomputed when the start changes and once more when the run ends (not for every iterate)."""
        if run.last is None or np.allclose(self.start, run.config.evaluation.initial_state):
            return None
        shown = self.shown_iterate(run)
        key = (id(run), tuple(self.start), run.stopped, shown.k)
        if self._start_rollout_key != key:
            self._start_rollout = run.exp.evaluate_iterate(shown, x0=self.start)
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
        self.plant_scene.restart()

    def _invalidate(self) -> None:
        self.shown_k = None

    # -- drawing --------------------------------------------------------------------
    def frame(self, dt: float) -> None:
        run = self.run
        if run is None or run.last is None:
            return
        now = time.monotonic()
        new_run = self.shown_k is None or self.shown_k[1] != id(run)
        shown = (self.shown_iterate(run).k, id(run))
        if self.shown_k != shown and (new_run or run.stopped or now - self.drawn_at >= SURFACE_PERIOD_S):
            self._draw_surfaces(run)
            self.shown_k, self.drawn_at = shown, now
            if new_run:
                self.first_drawn_at = now
        if self.plant_scene.animate:
            self._step_plant(run, dt)

    def _step_plant(self, run, dt: float) -> None:
        """What moves the plant each frame: the policy in closed loop (the online view replays episodes instead)."""
        self.plant_scene.advance(self.policy_of(run), dt, run.config.evaluation.duration_s)
