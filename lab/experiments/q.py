"""Experiments of the Q-function families: model-based DP, batch RL and online RL on discrete actions.

Their declared inputs (what the registry's `run` reads): `problem` (plant, reward, γ, actions),
`basis`, `transitions(rng)` (batch), `environment` (online).
"""

import threading
from collections import OrderedDict
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from lab.algorithms import actor_critic
from lab.algorithms.iterate import Iterate
from lab.algorithms.online import Environment
from lab.algorithms.problem import Problem, Transitions
from lab.approximators import BASES, Grid, QFunction
from lab.approximators.linear import greedy
from lab.common.colors import action_colors, image_of, to_uint8, viridis
from lab.compiled import ONLINE_STEPS, ROLLOUT_STEPS, pays
from lab.experiments import viewer
from lab.experiments.base import Q_LAYOUT, Experiment, Slice, record_map_axes, slice_grid
from lab.systems.held import Held
from lab.systems.rewards import quadratic_reward_one

_PLOT_FEATURES: OrderedDict = OrderedDict()  # (plant, basis, plot grid, slice) → φ of the drawn points
_PLOT_FEATURES_LOCK = threading.Lock()  # the page's tabs share it
SMALL_TABLE = 64  # Q entries: a table that summary.json holds at every iterate
SWATCH_PX = 8  # a swatch cell's side in the policy-colours image (the view scales it up)
Q_REFERENCE_LAYOUT = viewer.row(*Q_LAYOUT.children[:2], viewer.column(
    viewer.log_series("/reference/log10_error_v", "‖V̂ − V*‖∞ (exact reference)"),
    viewer.picture("/reference/error", "|V̂ − V*| (viridis from 0)"),
    viewer.picture("/reference/policy_differs", "greedy ≠ exact (dark)")), *Q_LAYOUT.children[2:])


def record_surfaces(rec, k: int, V: np.ndarray, policy_rgb: np.ndarray, policy: np.ndarray | None = None) -> None:
    """V over a 2-D slice (viridis over its range) and the policy's picture at iterate k; their values beside
    them as tensors (the policy's where it is a continuous action, the actor's)."""
    rec.image("surfaces/V", k, to_uint8(viridis(image_of(V))))
    rec.image("surfaces/policy", k, policy_rgb)
    rec.tensor("surfaces/V/values", k, image_of(V), ["state 1", "state 0"])
    if policy is not None:
        rec.tensor("surfaces/policy/values", k, image_of(policy), ["state 1", "state 0"])


def record_action_swatches(rec, labels: list[str], rgb: np.ndarray) -> None:
    """What the colours of the greedy-policy picture mean: a strip of swatches, each action's colour a cell with
    its name on it, once, in a view of its own (`surfaces/policy_colours`)."""
    if not rec.first("surfaces/policy_colours"):
        return
    n = len(labels)
    strip = np.repeat(np.repeat(to_uint8(rgb)[None], SWATCH_PX, axis=0), SWATCH_PX, axis=1)  # n cells in a row
    rec.picture("surfaces/policy_colours", strip)
    rec.points2d("surfaces/policy_colours/names", None, np.c_[(np.arange(n) + 0.5) * SWATCH_PX,
                                                              np.full(n, 0.3 * SWATCH_PX)],
                 colors=[[0, 0, 0]] * n, labels=labels)


@dataclass(eq=False)
class QExperiment(Experiment):
    discrete_problem = True
    @cached_property
    def system(self):
        plant = super().system
        hold = self.config.online.decision_steps if self.config.is_online else 1
        return Held(plant, hold) if hold > 1 else plant

    @cached_property
    def problem(self) -> Problem:
        actions = np.array(self.config.actions, float)[:, None]
        return Problem(self.system, self.reward, self.config.gamma, actions)

    @property
    def layout(self) -> viewer.Split:  # type: ignore[override]
        """Q_LAYOUT, with the exact reference's column before the plant when evaluation.reference asks for it."""
        return Q_REFERENCE_LAYOUT if self.config.evaluation.reference else Q_LAYOUT

    @cached_property
    def comparison(self):
        """The run measured against its problem's exact Q* (lab/experiments/exact.py) when evaluation.reference asks for it;
        the reference is computed at the first use (then cached on disk)."""
        if not self.config.evaluation.reference:
            return None
        from lab.experiments import exact

        return exact.Comparison(self, exact.reference(self))

    @cached_property
    def grid(self) -> Grid:
        return Grid(self.system.x_low, self.system.x_high, tuple(self.config.approximator.grid))

    @cached_property
    def basis(self):
        return BASES[self.config.approximator.type](self.system.x_low, self.system.x_high, self.config.approximator)

    def transitions(self, rng: np.random.Generator) -> Transitions:
        """Batch RL's data: `samples` transitions from states and actions drawn uniformly."""
        return self.problem.sample_transitions(self.config.samples, rng)

    @cached_property
    def environment(self) -> Environment:
        """What an online learner interacts with: episodes of online.episode_s from the lesson's start distribution."""
        cfg, s = self.config, self.system
        low, high = s.x_low, s.x_high
        if cfg.online.start == "uniform":
            reset = lambda rng: tuple(float(v) for v in rng.uniform(low, high))  # noqa: E731
        else:
            fixed = tuple(float(v) for v in cfg.evaluation.initial_state)
            reset = lambda rng: fixed  # noqa: E731
        plant, hold = s.held
        compiled = (plant.compiled_params(), hold, tuple(cfg.reward.q), float(cfg.reward.r)) \
            if plant.compiled_step in ONLINE_STEPS and cfg.reward.type == "quadratic" else None
        return Environment(reset=reset, step=s.step_one, reward=quadratic_reward_one(cfg.reward.q, cfg.reward.r),
                           steps=int(round(cfg.online.episode_s / s.dt)), u_low=float(s.u_low[0]),
                           u_high=float(s.u_high[0]), compiled=compiled)

    def q_function(self, theta: np.ndarray) -> QFunction:
        return QFunction(self.basis, theta, self.problem.actions)

    @property
    def is_actor_critic(self) -> bool:
        """The iterate's θ holds a critic and an actor (not a Q-function)."""
        return self.config.spec.policy == "actor"

    def policy(self, theta: np.ndarray):
        """The run's deterministic policy: the actor for actor-critic, else greedy in Q̂."""
        if self.is_actor_critic:
            return actor_critic.actor(self.basis, theta, float(self.system.u_low[0]), float(self.system.u_high[0]))
        return self.q_function(theta).policy

    def controller(self, it: Iterate):
        return self.policy(it.theta)

    # Greedy rollouts compiled where the plant and basis allow (lab/compiled/rollouts.py): True always, False
    # never, None where they pay for numba's start-up. The readable ones cost about ROLLOUT_STEP_S[plant] a step
    # plus ROLLOUT_ROW_S a step per rollout (numpy calls on all rows at once), the compiled ones COMPILED_ROW_S.
    compiled_rollouts: bool | None = None
    ROLLOUT_STEP_S = {"pendulum": 1.4e-4, "acrobot": 1e-3}  # the acrobot: 4 RK4 substeps a step
    ROLLOUT_ROW_S, COMPILED_ROW_S = 1e-6, 3e-7

    @cached_property
    def rollout_plan(self):
        """What the compiled rollouts need (lab.compiled.rollouts.rollout_plan), or None: the plant or the basis has
        no compiled form."""
        from lab.compiled.rollouts import rollout_plan

        return rollout_plan(self.system, self.basis)

    def evaluate_iterates(self, its: list[Iterate], x0=None):
        """Greedy rollouts of the iterates, compiled where the plant and the basis have a compiled form and it pays
        (lab/compiled/rollouts.py): the same steps as the readable `rollouts`, agreeing to rounding (the Q-values'
        sums in order), and the rewards from the same batched reward."""
        e = self.config.evaluation
        steps = int(round(e.duration_s / self.system.dt))
        compiled = self.compiled_rollouts
        if self.is_actor_critic or self.system.compiled_step not in ROLLOUT_STEPS:
            compiled = False
        elif compiled is None:
            per_step = self.ROLLOUT_STEP_S[self.system.name] + (self.ROLLOUT_ROW_S - self.COMPILED_ROW_S) * len(its)
            compiled = pays(steps * per_step)
        if not compiled or self.rollout_plan is None:
            return super().evaluate_iterates(its, x0)
        from lab.algorithms.evaluation import judge
        from lab.compiled import call, rollouts

        plan = self.rollout_plan
        starts = np.tile(np.asarray(e.initial_state if x0 is None else x0, float), (len(its), 1))
        S, d = starts.shape
        x, u = np.empty((S, steps + 1, d)), np.empty((S, steps, 1))
        thetas = np.ascontiguousarray(np.stack([it.theta for it in its]))  # iterates are often transposed views
        call(rollouts.greedy_rollouts, thetas, starts, steps, self.problem.actions[:, 0], plan.plant_kind, plan.plant,
             plan.hold, plan.basis, plan.active, x, u[:, :, 0])
        r = self.reward(x[:, :-1].reshape(S * steps, d), u.reshape(S * steps, 1), x[:, 1:].reshape(S * steps, d))
        return judge(np.arange(steps + 1) * self.system.dt, x, u, r.reshape(S, steps), self.config.gamma,
                     self.goal, e.hold_s)

    def controllers(self, its: list[Iterate]):
        """Greedy in each iterate's Q̂, row by row, with the features of all rows computed at once."""
        if self.is_actor_critic or len(its) == 1:
            return super().controllers(its)
        thetas, actions = np.stack([it.theta for it in its]), self.problem.actions
        return lambda x: actions[greedy(self.basis.q_rows(x, thetas))]

    def evaluate(self, theta: np.ndarray, x0=None):
        """Greedy closed-loop rollout on the numpy model from the lesson's initial state (or x0)."""
        return self.evaluate_iterate(Iterate(k=0, delta=0.0, theta=theta), x0)

    def critic_and_actor(self, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """V̂ and ĥ of actor-critic on the plot grid, as (plot_grid.shape) arrays."""
        c = self.plot_grid.centers
        return (self.basis.features(c) @ theta[:, 0]).reshape(self.plot_grid.shape), \
            self.policy(theta)(c)[:, 0].reshape(self.plot_grid.shape)

    @cached_property
    def plot_grid(self) -> Grid:
        """Where the page evaluates Q on a 2-D plant: the basis grid itself for interpolation, else a fine grid.
        (Plants of more dimensions are drawn on slices: `slice_grid`.)"""
        if self.config.approximator.type == "interpolation" or len(self.grid.shape) != 2:
            return self.grid
        return Grid(self.system.x_low, self.system.x_high, (61, 41))

    def q_on_plot_grid(self, theta: np.ndarray, cut: Slice | None = None) -> np.ndarray:
        """Q̂(x, u_j) on the plot grid (2-D plants) or on a slice (default: `default_slice`), shape (n0, n1, m)."""
        if len(self.system.x_low) == 2 and self.plot_grid is self.grid and self.basis.kind == "interpolation":
            return theta.reshape(*self.grid.shape, -1)  # φ(c_j) = δ_ij at the basis' own centers: Q̂ is θ
        if len(self.system.x_low) == 2:
            shape, phi = self.plot_grid.shape, self._plot_features(None, lambda: self.plot_grid.centers)
        else:
            cut = cut or self.default_slice
            grid, points = slice_grid(self.system, cut)
            shape, phi = grid.shape, self._plot_features(cut, lambda: points)
        return np.asarray(phi @ theta).reshape(*shape, -1)

    def q_at(self, theta: np.ndarray, points: np.ndarray) -> np.ndarray:
        """Q̂(x, u_j) at any states, (N, actions)."""
        return np.asarray(self.basis.features(points) @ theta)

    def _plot_features(self, cut: Slice | None, points):
        """φ of the points the page draws Q on: the same for every run of a basis, so computed once (LRU)."""
        key = (self.config.system, self.config.approximator.model_dump_json(), self.plot_grid.shape, cut)
        with _PLOT_FEATURES_LOCK:
            phi = _PLOT_FEATURES.pop(key, None)
        if phi is None:
            phi = self.basis.features(points())
        with _PLOT_FEATURES_LOCK:
            _PLOT_FEATURES[key] = phi
            while len(_PLOT_FEATURES) > 8:
                _PLOT_FEATURES.popitem(last=False)
        return phi

    def surfaces(self, theta: np.ndarray, cut: Slice | None = None) -> tuple[np.ndarray, np.ndarray]:
        """V = max_u Q and the greedy action index on the plot grid or slice, as 2-D arrays."""
        q = self.q_on_plot_grid(theta, cut)
        return q.max(axis=2), q.argmax(axis=2)

    # -- what the run records ---------------------------------------------------------------
    @cached_property
    def tables(self) -> list | None:
        """Q_0, Q_1, … of a small table (the cleaning robot's 6 × 2), kept for summary.json's `q_tables`."""
        if self.config.approximator.type != "tabular" or self.config.algorithm.name != "q_iteration":
            return None
        shape = (self.basis.n_features, len(self.config.actions))
        return [np.zeros(shape).tolist()] if shape[0] * shape[1] <= SMALL_TABLE else None

    def record_iterate(self, rec, it: Iterate) -> None:
        if self.tables is not None and it.theta is not None:
            self.tables.append(it.theta.tolist())

    def record_snapshot(self, rec, it: Iterate) -> None:
        """V and the greedy policy as images on a 2-D state space (with their axes and a legend), else Q as a table."""
        if self.is_actor_critic:
            V, h = self.critic_and_actor(it.theta)
            u_lo, u_hi = float(self.system.u_low[0]), float(self.system.u_high[0])
            record_surfaces(rec, it.k, V, to_uint8(viridis(image_of(h), u_lo, u_hi)), h)
            record_map_axes(rec, self.system, V.shape, self.default_slice.axes, ("surfaces/V", "surfaces/policy"))
            rec.document("surfaces/legend", it.k, f"**critic V̂(x)**: viridis, dark violet = {V.min():.4g}, yellow = {V.max():.4g}\n\n"
                                 f"**actor ĥ(x)**: viridis, dark violet = {u_lo:g}, yellow = {u_hi:g} "
                                 f"{self.system.input_units[0]}")
        elif len(self.system.x_low) >= 2:
            V, h = self.surfaces(it.theta)  # on the default slice for plants of more than 2 states
            record_surfaces(rec, it.k, V, to_uint8(action_colors(self.problem.actions)[image_of(h)]))
            record_map_axes(rec, self.system, V.shape, self.default_slice.axes, ("surfaces/V", "surfaces/policy"))
            unit = self.system.input_units[0]
            record_action_swatches(rec, [f"u = {a:g} {unit}" for a in self.problem.actions.ravel()],
                                   action_colors(self.problem.actions))
            rec.document("surfaces/legend", it.k, f"**V = max_u Q** (iteration {it.k}): viridis, dark violet = {V.min():.4g}, "
                                 f"yellow = {V.max():.4g}\n\n**greedy policy**: the action of each colour is named "
                                 "in the view above")
        else:
            rec.tensor("surfaces/Q", it.k, it.theta, ["state", "action"])

    def compare_to_reference(self, rec, it: Iterate) -> dict[str, float]:
        """‖Q̂ − Q*‖∞, ‖V̂ − V*‖∞ and the share of states where the greedy actions differ; on the plot grid, the
        maps of |V̂ − V*| and of those states."""
        c = self.comparison
        if c is None:
            return {}
        errors = c.errors(it.theta)
        for name, value in errors.items():  # the sup errors also as log₁₀: they fall over decades
            rec.scalar(f"reference/{name}", it.k, value)
            if name.startswith("error") and value > 0:
                rec.scalar(f"reference/log10_{name}", it.k, np.log10(value))
        q = self.q_on_plot_grid(it.theta)
        v_star, h_star = c.on_plot_grid
        error = np.abs(q.max(axis=2) - v_star)
        rec.image("reference/error", it.k, to_uint8(viridis(image_of(error), 0.0, max(float(error.max()), 1e-12))))
        shade = np.where(image_of(q.argmax(axis=2) != h_star), 0.15, 0.95)  # dark where the greedy actions differ
        rec.image("reference/policy_differs", it.k, to_uint8(np.repeat(shade[..., None], 3, axis=2)))
        return errors

    def record_final(self, rec, it: Iterate, rollout=None) -> dict:
        extra = super().record_final(rec, it, rollout)
        if self.comparison is not None and it is not None:
            extra["reference"] = self.comparison.final(it.theta, rollout)
        if self.tables is not None:
            extra["q_tables"] = self.tables
            extra["v_table"] = np.max(self.tables[-1], axis=1).tolist()  # V_ℓ = max_u Q_ℓ of the last iterate
        return extra

    def params(self, it: Iterate | None) -> dict[str, np.ndarray]:
        out = {} if it is None or it.theta is None else {"theta": it.theta}
        if self.basis.centers is not None:
            out["centers"] = self.basis.centers
        out["actions"] = self.problem.actions
        return out
