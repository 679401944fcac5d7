"""The wheeled pendulum's study: pick a controller (LQR, optSF, NFQ) and one of the seven initial conditions; the
robot runs it in MuJoCo, its cost fills the table, and its trajectories join the others' from that condition.
NFQ's learning curve and its greedy map come from the network view it extends."""

import html
import json
import threading

import numpy as np

from lab.charts import svg
from lab.compute.executor import ExecutorJobs
from lab.experiments.wheeled import (
    CONDITIONS,
    CONTROLLERS,
    ClosedLoop,
    WheeledStudyExperiment,
    closed_loop_job,
    curve_seeds,
    warm_optsf,
)
from lab.ui.views.base import ORDER
from lab.ui.views.online import NetworkView

COLORS = {"LQR": "#1f4fb0", "optSF": "#d35400", "NFQ": "#27ae60"}
MEAN_COLOR, SEED_COLOR, FAILED_COLOR = "#1f4fb0", "#b8c8e8", "#c0392b"  # Fig. 6: blue the average, red failures
NOT_RUN, RUNNING = "–", "running…"


class WheeledView(NetworkView):
    def __init__(self, session, lesson, config):
        super().__init__(session, lesson, config)
        gui, guard, post = self.client.gui, session.guard, session.post
        with gui.add_folder("Cost table: seven conditions", order=ORDER["lesson"] + 600) as folder:
            self.gui.append(folder)
            self.controller = gui.add_dropdown("controller", options=list(CONTROLLERS), initial_value="LQR",
                                               hint="the feedback the next condition runs with")
            self.condition_buttons = []
            for i, (x0, th0) in enumerate(CONDITIONS):
                button = gui.add_button(f"{i + 1}: x₀ = {x0:g} m, θ₀ = {th0:.3f} rad",
                                        hint="run the chosen controller from this condition (at rest)")
                guard.on_update(button, lambda _, i=i: post(lambda: self.run_condition(i)))
                self.condition_buttons.append(button)
            self.all_button = gui.add_button("run every controller from every condition")
            guard.on_update(self.all_button, lambda _: post(self.run_all))
            self.status = gui.add_html("")
            self.table = gui.add_html("")
            self.charts = gui.add_html("")
        with gui.add_folder("NFQ over seeds (the source's Fig. 6)", order=ORDER["lesson"] + 610) as folder:
            self.gui.append(folder)
            self.curves = gui.add_html("")
        self.loops: dict[tuple[str, int], ClosedLoop] = {}  # (controller, condition) → ClosedLoop, of this view's run
        self.pending: set[tuple[str, int]] = set()
        self.condition = 0  # whose trajectories the charts show
        self.playing = None  # the closed loop MuJoCo replays (None: NFQ's episodes)
        self.play_at = 0
        self.table_k = None
        self.optsf_state, self.optsf_key = "computing the optimal trajectories on the workers…", None
        self.curves_key = None
        self._warm(config)
        self._warm_curves(config)
        self._draw_table()

    # -- NFQ's learning curve over seeds, computed once per setting on the workers ------------------------------
    def _warm_curves(self, config) -> None:
        exp = WheeledStudyExperiment(config)
        key = None if not config.comparison.curve_seeds else json.dumps(exp.curve_settings(), sort_keys=True)
        if key == self.curves_key:
            return
        self.curves_key = key
        if key is None:
            self.curves.content = ""
            return
        seeds = curve_seeds(config)
        self.curves.content = (f'<div id="nfq-curves" style="font-size:12px">NFQ learning {len(seeds)} times '
                               f"(seeds {seeds[0]}–{seeds[-1]}) on the workers, {config.algorithm.max_iter} "
                               "episodes each, for the average learning curve…</div>")
        session = self.session

        def work() -> None:  # a thread of its own: it only waits for the workers' jobs
            try:
                curves, error = exp.nfq_curves(ExecutorJobs(session.executor)), None
            except Exception as err:  # shown, not raised: the rest of the page works without it
                curves, error = None, str(err)
            session.post(lambda: self._curves_done(key, seeds, curves, error))

        threading.Thread(target=work, name="nfq-curves", daemon=True).start()

    def _curves_done(self, key, seeds, curves, error) -> None:
        if key != self.curves_key:
            return
        if curves is None:
            self.curves.content = (f'<div id="nfq-curves" style="font-size:12px">NFQ\'s curves could not be computed: '
                                   f"{html.escape(str(error))}</div>")
            return
        cost, failed = curves["cost"], curves["failed"]
        k = np.arange(1, cost.shape[1] + 1)
        mean, fails = cost.mean(axis=0), failed.sum(axis=0)
        top = float(max(cost.max(), 1.0))
        markers = [svg.Marker(float(e), 1.08 * top, FAILED_COLOR, "a learner failed" if i == 0 else "",
                              hover=f"episode {e}: {fails[e - 1]} of {len(seeds)} failed")
                   for i, e in enumerate(k[fails > 0])]
        lines = [svg.Line(k, cost[i], SEED_COLOR, f"seed {s}" if i == 0 else "", width=0.8)
                 for i, s in enumerate(seeds)]
        lines.append(svg.Line(k, mean, MEAN_COLOR, f"mean of {len(seeds)} seeds", width=2.4))
        last = int(k[fails > 0][-1]) if fails.any() else 0
        chart = svg.Chart((1, float(k[-1])), (0, 1.6 * top), f"episode cost, NFQ over {len(seeds)} seeds",
                          "episode", "episode cost (Σ c)", lines=lines, markers=markers, x_integer=True,
                          id="nfq-curves-chart")
        self.curves.content = (
            f'<div id="nfq-curves" style="font-size:12px">{chart.svg()}<div>Red marks above: episodes in which at '
            f"least one of the {len(seeds)} learners failed (its episode ended in X⁻, cost 1); {int(fails.sum())} "
            f"failed episodes in all, the last at episode {last}. The source's Fig. 6 averages its learning "
            "processes the same way: failures stop after about 50 episodes there.</div></div>")

    # -- optSF, computed once per setting on the executor's workers ------------------------------------------------
    def _warm(self, config) -> None:
        key = json.dumps(WheeledStudyExperiment(config).optsf_settings(), sort_keys=True)
        if key == self.optsf_key:
            return
        self.optsf_key, self.optsf_state = key, "computing the optimal trajectories on the workers…"
        session = self.session

        def work() -> None:  # a thread of its own: it only waits for the workers' jobs
            try:
                fb = warm_optsf(config, ExecutorJobs(session.executor))
                text = (f"optSF ready: {fb.solved} optimal trajectories ({fb.failed} failed), {fb.samples:,} "
                        f"samples, {fb.model.w.size} weights, held-out error {fb.mse:.2g}")
            except Exception as err:  # shown, not raised: LQR and NFQ still work
                text = f"optSF could not be computed: {err}"
            session.post(lambda: self._optsf_done(key, text))

        threading.Thread(target=work, name="optsf", daemon=True).start()

    def _optsf_done(self, key, text: str) -> None:
        if key == self.optsf_key:
            self.optsf_state = text
            self._draw_table()

    def on_run(self, run) -> None:
        super().on_run(run)
        self.loops, self.pending, self.playing = {}, set(), None
        self._warm(run.config)
        self._warm_curves(run.config)
        self._draw_table()
        self.charts.content = ""

    # -- running the controllers -------------------------------------------------------------------------------
    def run_condition(self, i: int, controller: str | None = None) -> None:
        controller = controller or self.controller.value
        run = self.run
        if controller not in CONTROLLERS or not 0 <= i < len(CONDITIONS):
            return
        if run is None:
            self.session.guard.report("start a run first (NFQ's network comes from it)")
            return
        if controller == "optSF" and not self.optsf_state.startswith("optSF ready"):
            self.session.guard.report(f"optSF is not ready yet: {self.optsf_state}")
            return
        if controller == "NFQ" and (run.last is None or run.last.theta is None):
            self.session.guard.report("NFQ has no network yet: wait for its first episode")
            return
        self.condition = i
        key = (controller, i)
        if key in self.loops:
            self._play(self.loops[key])
            self._draw_charts()
            return
        theta = run.last.theta if controller == "NFQ" else None
        self.pending.add(key)
        start = (*CONDITIONS[i], 0.0, 0.0)
        this_run = run

        def done(event) -> None:  # the executor's reader thread
            self.session.post(lambda: self._loop_done(this_run, key, event, controller == self.controller.value))

        self.session.executor.call(closed_loop_job, (run.config, controller, theta, start), done)
        self._draw_table()

    def run_all(self) -> None:
        for controller in CONTROLLERS:
            for i in range(len(CONDITIONS)):
                if (controller, i) not in self.loops and (controller, i) not in self.pending:
                    if controller == "optSF" and not self.optsf_state.startswith("optSF ready"):
                        continue
                    if controller == "NFQ" and (self.run is None or self.run.last is None):
                        continue
                    self.run_condition(i, controller)

    def _loop_done(self, run, key, event, play: bool) -> None:
        if run is not self.run:
            return  # a closed loop of an earlier run
        self.pending.discard(key)
        if event.error:
            self.session.guard.report(f"{key[0]} from condition {key[1] + 1}: {event.error}")
        else:
            self.loops[key] = event.result
            if play and key[1] == self.condition:
                self._play(event.result)
        self._draw_table()
        self._draw_charts()

    def _play(self, loop) -> None:
        """MuJoCo replays the closed loop at the plant's sampling (every 10th of its 1 ms states)."""
        every = max(1, int(round(self.system.dt / (loop.t[1] - loop.t[0]))))
        self.playing, self.play_at = loop.x[::every], 0

    def _step_plant(self, run, dt: float) -> None:
        if self.playing is None:
            super()._step_plant(run, dt)
            return
        steps = self.plant_scene.samples_due(dt, self.system.dt)
        chunk = self.playing[self.play_at : self.play_at + steps]
        if len(chunk):
            self.plant_scene.show(chunk, new=self.play_at == 0)
        self.play_at += steps
        if self.play_at > len(self.playing) + int(1.0 / self.system.dt):
            self.play_at = 0  # loop after a second's pause

    # -- drawing -----------------------------------------------------------------------------------------------
    def _cell(self, controller: str, i: int) -> str:
        key = (controller, i)
        if key in self.pending:
            return RUNNING
        loop = self.loops.get(key)
        if loop is None:
            return NOT_RUN
        return f"{loop.cost:.2f}" if loop.stabilized else "not stabilized"

    def _draw_table(self) -> None:
        t_f = self.config.comparison.t_f
        nfq_k = "" if self.run is None or self.run.last is None else f" (network of episode {self.run.last.k})"
        head = "".join(f'<th style="color:{COLORS[c]}">J {c}</th>' for c in CONTROLLERS)
        rows = []
        for i, (x0, th0) in enumerate(CONDITIONS):
            cells = "".join(f'<td id="cost-{c.lower()}-{i + 1}">{self._cell(c, i)}</td>' for c in CONTROLLERS)
            mark = ' style="font-weight:bold"' if i == self.condition else ""
            rows.append(f"<tr{mark}><td>{i + 1}</td><td>{x0:g}</td><td>{th0:.3f}</td>{cells}</tr>")
        self.table.content = (
            f'<div style="font-size:12px">J = x(t_f)ᵀSx(t_f) + ∫ xᵀQx + Ru² dt over t_f = {t_f:g} s; '
            f'"not stabilized": fell, or not in X⁺ over the last second of t_f + 4 s. NFQ{html.escape(nfq_k)}.</div>'
            f'<table id="cost-table" style="font-size:12px;border-collapse:collapse;text-align:right">'
            f"<tr><th>#</th><th>x₀ (m)</th><th>θ₀ (rad)</th>{head}</tr>{''.join(rows)}</table>")
        self.status.content = f'<div id="optsf-status" style="font-size:12px">{html.escape(self.optsf_state)}</div>'

    def _draw_charts(self) -> None:
        """x(t), θ(t) and τ(t) of every controller run from the chosen condition, overlaid."""
        loops = [self.loops[(c, self.condition)] for c in CONTROLLERS if (c, self.condition) in self.loops]
        if not loops:
            self.charts.content = ""
            return
        t_f = self.config.comparison.t_f
        every = 10  # 10 ms of the 1 ms states: enough for the eye
        shown = []  # each loop up to its fall (a fallen body spins on: its x and θ would swamp the others)
        for lp in loops:
            fell = np.flatnonzero(np.abs(lp.x[:, 1]) >= np.pi / 2)
            end = int(fell[0]) + 1 if len(fell) else len(lp.t)
            label = lp.controller + (f" (falls at t = {lp.t[end - 1]:.2f} s)" if len(fell) else "")
            shown.append((lp, slice(0, end, every), label))
        charts = []
        for key, name, unit, values in (("x", "x", "m", lambda lp: lp.x[:, 0]),
                                        ("theta", "θ", "rad", lambda lp: lp.x[:, 1]),
                                        ("tau", "τ", "N m", lambda lp: lp.u)):
            lines = [svg.Line(lp.t[cut], values(lp)[cut], COLORS[lp.controller], label) for lp, cut, label in shown]
            charts.append(svg.Chart(None, None, f"{name}(t) from condition {self.condition + 1}", "t (s)",
                                    svg.with_unit(name, unit), lines=lines, vlines=[(t_f, "#888", "t_f")],
                                    id=f"wheeled-{key}-chart"))
        self.charts.content = "".join(c.svg() for c in charts)

    def frame(self, dt: float) -> None:
        super().frame(dt)
        run = self.run
        k = None if run is None or run.last is None else (run.last.k // 10, run.stopped)
        if k != self.table_k:  # the table names NFQ's episode: redrawn every 10 episodes and at the end
            self.table_k = k
            self._draw_table()
