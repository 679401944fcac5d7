"""RL + MPC on the oscillating masses: the learned terminal value V_θ as a surface and the one-step MPC's input
as a map over the two positions, the mean return per fit against the nominal MPCs', each controller's ‖x‖∞ from
the start against the reward's box, and MuJoCo's masses replaying the chosen controller's closed loop."""

import html

import numpy as np

from lab.charts import svg
from lab.common.colors import to_uint8, viridis
from lab.experiments.rl_mpc import LEARNED, rows_policy
from lab.ui import scene as sc
from lab.ui.views.base import CAPTION_Y, ORDER, AnimatedPlantView
from lab.ui.views.html import legend_html

LEARNED_COLOR, TRAINING_COLOR = "#1f4fb0", "#9bb7e8"
LOOPS_KEPT = 32  # closed loops remembered (starts × controllers × fits)
NOMINAL_COLORS = ("#d35400", "#8e44ad", "#27ae60")  # N on its model, 1 on its model, N on the true model


class RLMPCView(AnimatedPlantView):
    every_iterate = True  # each fit is a point of the learning curve
    session_plots = ()
    finished_word = "done"
    extras = ("rl_mpc_baselines",)

    def __init__(self, session, lesson, config):
        super().__init__(session, lesson, config)
        gui = self.client.gui
        with gui.add_folder("RL + MPC", order=ORDER["lesson"]) as folder:
            self.gui.append(folder)
            self.curve = gui.add_html("")
            self.loops = gui.add_html("")
            self.table = gui.add_html("")
            self.combined = gui.add_html("")
        self.caption("/captions/surface", "learned V_θ(x)", (sc.SURFACE_ORIGIN[0],
                                                                                       CAPTION_Y, 0))
        self.caption("/captions/policy", "RL + MPC N = 1: u(x)", (sc.POLICY_ORIGIN[0], CAPTION_Y, 0))
        self.baselines_of, self.replay, self.replay_at, self.replay_key = None, None, 0, None
        self.curve_key = self.combined_of = None
        self.loop_cache: dict[tuple, tuple[np.ndarray, np.ndarray]] = {}

    @staticmethod
    def _names(config) -> list[str]:
        N = config.rl_mpc.horizon
        return [f"MPC N = {N}, its model", "MPC N = 1, its model", f"MPC N = {N}, true model"]

    def _view_controls(self, gui) -> None:
        self.legend = gui.add_html("")
        self.shown = gui.add_dropdown("controller in MuJoCo", options=[LEARNED, *self._names(self.config)],
                                      initial_value=LEARNED, hint="whose closed loop the masses replay")
        self.chosen = LEARNED  # the dropdown's value as its guard accepted it
        self.session.guard.on_update(self.shown, lambda e: self._choose(str(e.target.value)))

    def _choose(self, name: str) -> None:  # viser thread: the value the guard accepted, read now
        self.session.post(lambda: setattr(self, "chosen", name))

    def progress_rows(self, run) -> list[tuple[str, str, str]]:
        last = run.last
        return [("fit of V_θ", "readout-k", str(last.k if last else 0)),
                ("mean return, RL + MPC", "readout-return",
                 f"{last.diagnostics['greedy_return']:.2f}" if last else "–"),
                ("model (springs, masses)", "readout-model",
                 f"{run.config.rl_mpc.model_stiffness:g} k, {run.config.rl_mpc.model_mass:g} m")]

    def evaluation_rows(self, run, gamma_changed: bool = False) -> list[tuple[str, str, str]]:
        return []

    def policy_of(self, run):
        return run.exp.controller(self.shown_iterate(run))

    def on_run(self, run) -> None:
        if run.config.rl_mpc.horizon != self.config.rl_mpc.horizon:
            self.shown.options = [LEARNED, *self._names(run.config)]
            self.chosen = LEARNED
        super().on_run(run)
        self.baselines_of = None
        self._restart_replay()
        w = 1.5 * run.config.rl_mpc.start_width
        self.plant_scene.set_map((0, 2), (-w, -w), (w, w))

    def _restart_replay(self) -> None:
        self.replay, self.replay_at, self.replay_key = None, 0, None

    # -- drawing ------------------------------------------------------------------------------------------------
    def frame(self, dt: float) -> None:
        super().frame(dt)
        run = self.run
        if run is None:
            return
        baselines = run.extras.get("rl_mpc_baselines")
        if baselines is not None and self.baselines_of is not run:
            self.baselines_of = run
            self._draw_tables(run)
        self._draw_curve(run)
        self._draw_combined(run)

    def _draw_curve(self, run) -> None:
        """The mean return per fit (without and with noise) and the nominal MPCs' as dashed lines."""
        baselines = run.extras.get("rl_mpc_baselines") or {}
        key = (id(run), len(run.history), bool(baselines))
        if key == self.curve_key:
            return
        self.curve_key = key
        k = np.array([e["k"] for e in run.history], float)
        lines = [svg.Line(k, np.array([e["greedy_return"] for e in run.history], float), LEARNED_COLOR,
                          f"{LEARNED}, no noise", width=2.4),
                 svg.Line(k, np.array([e["episode_return"] for e in run.history], float), TRAINING_COLOR,
                          "its training episodes, with noise", width=1.2)]
        x_span = (0.5, max(run.config.rl_mpc.iterations, 2) + 0.5)
        for name, color in zip(self._names(run.config), NOMINAL_COLORS):
            if name in baselines:
                lines.append(svg.Line(np.array(x_span), np.full(2, baselines[name]["mean_return"]), color, name,
                                      "6 4"))
        values = np.concatenate([line.y for line in lines]) if len(k) else np.array([-1.0, 0.0])
        lo, hi = float(values.min()), float(values.max())
        room = max(hi - lo, 1.0)  # above the data: the legend's rows
        self.curve.content = svg.Chart(x_span, (lo - 0.1 * room, hi + 1.2 * room),
                                       "mean return from the fixed starts, per fit of V_θ", "fit", "return",
                                       lines=lines, id="rl-mpc-curve", x_integer=True, empty_text="no fit yet").svg()

    def _draw_combined(self, run) -> None:
        """The source's combined picture, once the run has it (summary.json's mpc.fidelity): mean return against
        model error for RL + MPC N = 1 and the nominal MPCs on each model, with the good- and bad-model
        baselines (nominal N on the true model, and on the lesson's)."""
        if self.combined_of is run:
            return
        rows = ((run.summary or {}).get("mpc") or {}).get("fidelity")
        if not rows:
            text = ("" if run.config.rl_mpc.fidelity_points == 0 or run.summary is not None else
                    '<div id="rl-mpc-combined" style="font-size:12px">the combined picture (every model from the true '
                    "one to 1.25 × the lesson's): computed when the fits end…</div>")
            if self.combined.content != text:
                self.combined.content = text
            return
        self.combined_of = run
        N = run.config.rl_mpc.horizon
        t = np.array([r["model_error"] for r in rows])
        lines = [svg.Line(t, np.array([r[name] for r in rows]), color, name, width=2.4 if name == LEARNED else 1.6)
                 for name, color in ((LEARNED, LEARNED_COLOR), (f"MPC N = {N}, its model", NOMINAL_COLORS[0]),
                                     ("MPC N = 1, its model", NOMINAL_COLORS[1]))]
        good, bad = rows[0][f"MPC N = {N}, its model"], next((r[f"MPC N = {N}, its model"] for r in rows
                                                              if abs(r["model_error"] - 1) < 1e-9), None)
        span = np.array([0.0, float(t[-1])])
        lines.append(svg.Line(span, np.full(2, good), NOMINAL_COLORS[2], f"baseline: N = {N}, good model", "6 4"))
        if bad is not None:
            lines.append(svg.Line(span, np.full(2, bad), "#888888", f"baseline: N = {N}, bad model", "6 4"))
        values = np.concatenate([ln.y for ln in lines])
        lo, hi = float(values.min()), float(values.max())
        room = max(hi - lo, 1.0)
        c = run.config.rl_mpc
        chart = svg.Chart((0, float(t[-1])), (lo - 0.1 * room, hi + 1.4 * room), "mean return against model error",
                          f"model error (0: true model, 1: springs × {c.model_stiffness:g}, masses × {c.model_mass:g})",
                          "mean return", lines=lines, vlines=[(1.0, "#555555", "the lesson's model")], id="rl-mpc-combined-chart")
        self.combined.content = f'<div id="rl-mpc-combined">{chart.svg()}</div>'

    def _draw_surfaces(self, run) -> None:
        exp, shown = run.exp, self.shown_iterate(run)
        g, V = exp.value_slice(shown)
        p1, p2 = np.meshgrid(g, g, indexing="ij")
        x = np.zeros((p1.size, 4))
        x[:, 0], x[:, 2] = p1.ravel(), p2.ravel()
        u = exp.controller(shown)(x)[:, 0].reshape(V.shape)
        lo, hi = float(V.min()), float(V.max())
        u_lo, u_hi = float(exp.system.u_low[0]), float(exp.system.u_high[0])
        s = self.client.scene
        self.put(s.add_mesh_trimesh("/surface", sc.surface_mesh(V, lo, hi), position=sc.SURFACE_ORIGIN))
        img = to_uint8(viridis(np.ascontiguousarray(u.T[::-1]), u_lo, u_hi))
        self.put(s.add_image("/policy/map", img, render_width=1.0, render_height=1.0, position=sc.POLICY_ORIGIN))
        low, high = np.array([g[0], g[0]]), np.array([g[-1], g[-1]])
        for name, origin in (("surface", sc.SURFACE_ORIGIN), ("policy", sc.POLICY_ORIGIN)):
            self.map_captions(name, (0, 2), low, high, origin)
        self.legend.content = (legend_html(lo, hi, None, "V_θ(x), velocities 0") + legend_html(u_lo, u_hi, None,
                                                                                                "u(x), N"))
        self.drawn = f"run {run.recording.parent.name.rsplit('-', 1)[-1]} · fit {shown.k}"
        self._draw_tables(run)

    def _loop_of(self, run, name: str) -> tuple[np.ndarray, np.ndarray] | None:
        """The closed loop of a controller from the View's start (the lesson's start: the worker's, for the nominal
        ones); None until the run has an iterate. Each is computed once per run, start and fit: another start
        costs the nominal MPCs one QP a step here, once."""
        exp = run.exp
        if name == LEARNED and run.last is None:
            return None
        key = (id(run), name, tuple(self.start), self.shown_iterate(run).k if name == LEARNED else None)
        if key not in self.loop_cache:
            baselines = run.extras.get("rl_mpc_baselines")
            if name == LEARNED:
                loop = exp.closed_loop(exp.controller(self.shown_iterate(run)), self.start)
            elif baselines is not None and np.allclose(self.start, run.config.evaluation.initial_state):
                loop = baselines[name]["x"], baselines[name]["u"]
            else:
                loop = exp.closed_loop(rows_policy(exp.nominal_controllers()[name]), self.start)
            kept = [(k, v) for k, v in self.loop_cache.items() if k[0] == id(run)][-(LOOPS_KEPT - 1):]
            self.loop_cache = dict(kept + [(key, loop)])  # this run's latest few
        return self.loop_cache[key]

    def _draw_tables(self, run) -> None:
        """‖x_t‖∞ of every controller from the View's start, and the comparison table."""
        eps, dt = run.config.rl_mpc.epsilon, run.exp.system.dt
        baselines = run.extras.get("rl_mpc_baselines")
        names = [LEARNED, *self._names(run.config)] if baselines is not None else [LEARNED]
        lines, rows = [], []
        for name, color in zip(names, (LEARNED_COLOR, *NOMINAL_COLORS)):
            loop = self._loop_of(run, name)
            if loop is None:
                continue
            x, u = loop
            outside = int((np.abs(x[:-1]).max(axis=1) > eps).sum())
            lines.append(svg.Line(dt * np.arange(len(x)), np.abs(x).max(axis=1), color,
                                  f"{name}: {outside} steps outside", width=2.4 if name == LEARNED else 1.6))
            score = (run.last.diagnostics["greedy_return"] if name == LEARNED else baselines[name]["mean_return"])
            rows.append(f'<tr><td style="color:{color};text-align:left">{html.escape(name)}</td>'
                        f"<td>{score:.2f}</td><td>{-outside}</td><td>{svg.number(float(np.abs(u).max()), 3)}</td></tr>")
        top = max([float(np.nanmax(line.y)) for line in lines] + [2 * eps]) * 1.8  # room for the legend
        chart = svg.Chart(None, (0, top), "‖x_t‖∞ from the start (View), and the reward's box", "t (s)", "‖x‖∞",
                          lines=lines, hlines=[(eps, "#555555", f"ε = {eps:g}: reward 0 below, −1 above")],
                          id="rl-mpc-loops")
        self.loops.content = chart.svg()
        waiting = "" if baselines is not None else "<div>nominal MPCs: solving their QPs in the worker…</div>"
        self.table.content = (
            f'<div id="rl-mpc-table" style="font-size:12px">{waiting}<table style="text-align:right">'
            f"<tr><th></th><th>mean return, {run.config.rl_mpc.trials} fixed starts</th><th>return from the start"
            "</th><th>max |u|</th></tr>" + "".join(rows) + "</table></div>")

    def _step_plant(self, run, dt: float) -> None:
        """Replay the chosen controller's closed loop from the View's start (the numpy plant's states)."""
        key = (id(run), self.chosen, tuple(self.start), run.last.k if run.last else None,
               self.baselines_of is run)
        if self.replay_key != key:
            loop = self._loop_of(run, self.chosen)
            if loop is None:
                return
            self.replay, self.replay_at, self.replay_key = loop[0], 0, key
        steps = self.plant_scene.samples_due(dt, run.exp.system.dt)
        chunk = self.replay[self.replay_at : self.replay_at + steps]
        if len(chunk):
            self.plant_scene.show(chunk, new=self.replay_at == 0)
        self.replay_at += steps
        if self.replay_at > len(self.replay) + int(1.0 / run.exp.system.dt):
            self.replay_at = 0  # loop after a second's pause
