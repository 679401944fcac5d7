"""The online learners' view: the pendulum's Q surface and policy map as they take shape, the learning curve
against fuzzy Q-iteration's return, and the latest episode replayed in MuJoCo (what the learner actually did)."""

import html

import numpy as np

from lab.common.colors import to_uint8, viridis
from lab.ui import scene as sc
from lab.ui.views.base import ORDER
from lab.ui.views.html import legend_html
from lab.ui.views.learning_curve import LearningCurve
from lab.ui.views.state_space import StateSpaceView
from lab.ui.views.timeline import Timeline


class OnlineView(StateSpaceView):
    extras: tuple[str, ...] = ("reference_return", "exact_reference")  # fuzzy QI's return; the exact Q*

    def __init__(self, session, lesson, config):
        super().__init__(session, lesson, config)
        gui = self.client.gui
        with gui.add_folder("Learning curve", order=ORDER["lesson"] + 850) as folder:
            self.gui.append(folder)
            self.curve = self.learning_curve(gui, config)
        self.reference = None
        self.replay, self.replay_at, self.replay_of = None, 0, None

    def learning_curve(self, gui, config) -> LearningCurve:
        return LearningCurve(gui, config.gamma, "fuzzy Q-iteration")

    def on_run(self, run) -> None:
        super().on_run(run)
        self.reference = run.extras.get("reference_return")  # computed in the run's worker, not the page's thread
        self.replay, self.replay_of = None, None

    def frame(self, dt: float) -> None:
        super().frame(dt)
        if self.run is not None:
            self.curve.update(self.run, self.reference)

    def _step_plant(self, run, dt: float) -> None:
        """Replay the newest finished episode's states in MuJoCo at the animation speed, then take the next one."""
        if self.plant_scene.sim is None or run.last is None or run.last.trajectory is None:
            return
        new = self.replay is None or self.replay_at >= len(self.replay)
        if new:
            self.replay, self.replay_at, self.replay_of = run.last.trajectory, 0, run.last.k
        steps = self.plant_scene.samples_due(dt, run.exp.system.dt)  # one control period apart
        first = self.replay_at == 0  # (a frame may play no sample: the episode's trail starts with its first)
        chunk = self.replay[self.replay_at:self.replay_at + steps]
        self.replay_at += steps
        if len(chunk):
            self.plant_scene.show(chunk, first)

    def readout_rows(self) -> list[tuple[str, str, str]]:
        run = self.run
        if run is None or run.last is None:
            return []
        d = run.last.diagnostics
        rates = (("ε, α", "readout-epsilon", f"{d['epsilon']:.3f}, {d['alpha']:.3f}") if "epsilon" in d else
                 ("α_c, α_a, σ", "readout-rates", f"{d['alpha_critic']:g}, {d['alpha_actor']:g}, {d['sigma']:g}"))
        return [("samples", "readout-samples", f"{d['samples']:,}"), rates,
                ("animated episode", "readout-episode", str(self.replay_of or "–")),
                ("fuzzy-QI return", "readout-reference", "–" if self.reference is None else f"{self.reference:.1f}")]


class NetworkView(OnlineView):
    """DQN and NFQ: the learning curve (steps balanced per episode, or NFQ's cost), the network's greedy map and
    max_u Q on a slice, the latest episode replayed."""

    extras = ()

    def learning_curve(self, gui, config) -> LearningCurve:
        steps = int(round(config.online.episode_s / self.system.dt))
        if config.algorithm.name != "dqn":
            gui.add_html('<div id="nfq-sign" style="font-size:12px">NFQ learns a cost: the surface and the map show '
                         "−Q, so that V = max_u (−Q) = −min_u Q is minus the cost-to-go and the greedy action is "
                         "NFQ's argmin.</div>")
            return LearningCurve(gui, config.gamma, "never reaching X⁺", "cost per episode (NFQ's: 0 in X⁺, 0.01 a "
                                 "step elsewhere, 1 for a fall)", value="episode_cost", y_label="cost")
        return LearningCurve(gui, config.gamma, f"the whole episode ({steps})", "steps balanced per episode",
                             value="length", y_label="steps",
                             trial=("greedy_steps", "greedy network, no exploration (mean of 10 starts)"))

    def on_run(self, run) -> None:
        super().on_run(run)
        steps = int(round(run.config.online.episode_s / run.exp.system.dt))
        self.reference = steps * (1.0 if run.config.algorithm.name == "dqn" else 0.01)

    def evaluation_rows(self, run, gamma_changed: bool = False) -> list[tuple[str, str, str]]:
        """The rollout's return counts the lesson's reward; the network learns its own task's: said beside it."""
        learns = ("Gymnasium's +1 per step balanced" if run.config.algorithm.name == "dqn" else
                  "NFQ's cost (0 in X⁺, 0.01 a step elsewhere, 1 for a fall)")
        note = (f"the return counts the lesson's {run.config.reward.type} reward; the network learns {learns}, "
                "which V on the surface and the learning curve show")
        return [*super().evaluation_rows(run, gamma_changed), ("", "readout-reward-note", html.escape(note))]

    def readout_rows(self) -> list[tuple[str, str, str]]:
        run = self.run
        if run is None or run.last is None:
            return []
        d = run.last.diagnostics
        seen = d.get("steps", d.get("transitions", 0))
        return [("steps taken" if "steps" in d else "transitions refitted", "readout-samples", f"{seen:,}"),
                ("ε", "readout-epsilon", f"{d['epsilon']:.3f}"), ("loss", "readout-loss", f"{d['loss']:.3g}"),
                ("animated episode", "readout-episode", str(self.replay_of or "–"))]


class ActorCriticView(OnlineView):
    """Actor-critic: the critic V̂ as the surface and the actor's continuous action as the map, side by side."""

    def __init__(self, session, lesson, config):
        super().__init__(session, lesson, config)
        self.caption("/captions/surface", "critic V̂(x)", (sc.SURFACE_ORIGIN[0], -0.72, 0))
        self.caption("/captions/policy", "actor ĥ(x)", (sc.POLICY_ORIGIN[0], -0.72, 0))

    q_surfaces = False

    def _view_controls(self, gui) -> None:
        self.legend = gui.add_html("")
        self.timeline = Timeline(gui, self.session.guard, lambda: self.session.post(self._recalled))

    def policy_of(self, run):
        return run.exp.policy(self.shown_iterate(run).theta)

    def _draw_surfaces(self, run) -> None:
        exp, shown = run.exp, self.shown_iterate(run)
        V, h = exp.critic_and_actor(shown.theta)
        lo, hi = float(V.min()), float(V.max())
        u_lo, u_hi = float(exp.system.u_low[0]), float(exp.system.u_high[0])
        s = self.client.scene
        self.put(s.add_mesh_trimesh("/surface", sc.surface_mesh(V, lo, hi), position=sc.SURFACE_ORIGIN))
        img = to_uint8(viridis(np.ascontiguousarray(h.T[::-1]), u_lo, u_hi))
        self.put(s.add_image("/policy/map", img, render_width=1.0, render_height=1.0, position=sc.POLICY_ORIGIN))
        self.legend.content = (legend_html(lo, hi, None, "critic V̂(x)") + legend_html(u_lo, u_hi, None, "actor ĥ(x), V")
                               + f'<div id="actor-range" style="font-size:12px">actor on the map: '
                               f'{html.escape(f"{h.min():.2f} … {h.max():.2f}")} V</div>')
        self.drawn = f"run {run.recording.parent.name.rsplit('-', 1)[-1]} · iteration {shown.k}"
