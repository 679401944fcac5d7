"""From a validated ExperimentConfig to the pure objects that run it (plant, problem, basis, algorithm).

Shared by the headless runner and the browser sessions, so both run exactly the same thing.
"""

from collections.abc import Iterator
from dataclasses import dataclass
from functools import cached_property, lru_cache

import numpy as np

from lab.algorithms import ALGORITHMS, actor_critic, function_approximation, td_control
from lab.algorithms.online import Environment, Schedule
from lab.algorithms.iterate import Iterate
from lab.approximators import GRID_BASES, MLP, Grid, LinearModel, LocalLinearRegression, QFunction, TileCoding
from lab.colors import action_colors, to_uint8
from lab.config import ONLINE, ExperimentConfig
from lab.evaluation import GoalRegion, Rollout, batched_returns, evaluate, goal_region
from lab.problem import Problem
from lab.systems import SYSTEMS
from lab.systems.held import Held
from lab.systems.rewards import quadratic_reward_one

MODEL_BASED = ("q_iteration", "fuzzy_q_iteration")
SLICE_SHAPE = (41, 41)


@dataclass(frozen=True)
class Slice:
    """A 2-D cut through a state space: `axes` vary over their bounds, the other states stay at `values`."""

    axes: tuple[int, int]
    values: tuple[float, ...]
FROM_SAMPLES = ("fitted_q_iteration", "lspi")


def slice_grid(system, cut: Slice, shape: tuple[int, int] = SLICE_SHAPE) -> tuple[Grid, np.ndarray]:
    """A 2-D grid over the slice's two axes, and its points in the full state space (other states fixed)."""
    axes = list(cut.axes)
    grid = Grid(system.x_low[axes], system.x_high[axes], shape)
    points = np.tile(np.array(cut.values, float), (grid.size, 1))
    points[:, axes] = grid.centers
    return grid, points


@dataclass(eq=False)
class Experiment:
    config: ExperimentConfig
    layout = "q"  # the recording's blueprint

    @cached_property
    def system(self):
        plant = SYSTEMS[self.config.system]()
        hold = self.config.online.decision_steps if self.config.is_online else 1
        return Held(plant, hold) if hold > 1 else plant

    @cached_property
    def reward(self):
        r = self.config.reward
        return self.system.reward(r.type, q=r.q, r=r.r)

    @cached_property
    def problem(self) -> Problem:
        actions = np.array(self.config.actions, float)[:, None]
        return Problem(self.system, self.reward, self.config.gamma, actions)

    @cached_property
    def grid(self) -> Grid:
        return Grid(self.system.x_low, self.system.x_high, tuple(self.config.approximator.grid))

    def make_basis(self, kind: str):
        a = self.config.approximator
        if kind == "rbf":
            return GRID_BASES[kind](self.grid, a.width)
        if kind == "tiles":
            return TileCoding(self.system.x_low, self.system.x_high, tuple(a.grid), a.tilings)
        if kind in GRID_BASES:
            return GRID_BASES[kind](self.grid)
        raise ValueError(f"approximator.type {kind!r} is not a linear basis; use tabular, interpolation, rbf or tiles")

    @cached_property
    def basis(self):
        return self.make_basis(self.config.approximator.type)

    @property
    def is_control(self) -> bool:
        return self.config.algorithm.name != "function_approximation"

    def iterates(self) -> Iterator[Iterate]:
        """A fresh generator of the configured algorithm's iterates."""
        cfg = self.config
        rng = np.random.default_rng(cfg.seed)
        name = cfg.algorithm.name
        if name == "function_approximation":
            return self._compare_approximators(rng)
        if name == "q_iteration" and cfg.approximator.type != "tabular":
            raise ValueError("q_iteration needs approximator.type = 'tabular'")
        if name in ONLINE:
            return self._online(rng)
        run = ALGORITHMS[name]
        if name in MODEL_BASED:
            return run(self.problem, self.basis)
        data = self.problem.sample_transitions(cfg.samples, rng)
        if name == "fitted_q_iteration":
            return run(self.problem, self.basis, data, ridge=cfg.algorithm.ridge)
        return run(self.problem, self.basis, data)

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
        return Environment(reset=reset, step=s.step_one, reward=quadratic_reward_one(cfg.reward.q, cfg.reward.r),
                           steps=int(round(cfg.online.episode_s / s.dt)), u_low=float(s.u_low[0]),
                           u_high=float(s.u_high[0]))

    def _online(self, rng: np.random.Generator) -> Iterator[Iterate]:
        o = self.config.online
        if self.config.algorithm.name == "actor_critic":
            return actor_critic.run(self.environment, self.basis, self.config.gamma, Schedule(o.alpha_critic),
                                    Schedule(o.alpha_actor), o.sigma, rng)
        alpha = Schedule(o.alpha, o.alpha_decay)
        epsilon = Schedule(o.epsilon, o.epsilon_decay, o.epsilon_min)
        if self.config.algorithm.name == "sarsa":
            return td_control.sarsa(self.environment, self.basis, self.problem.actions, self.config.gamma, alpha,
                                    epsilon, rng)
        return td_control.q_learning(self.environment, self.basis, self.problem.actions, self.config.gamma, alpha,
                                     epsilon, rng, replay_batch=o.replay_batch if o.replay else 0)

    def reference_return(self, starts: int = 200) -> float:
        """Mean discounted return, over this lesson's episode starts, of fuzzy Q-iteration's near-optimal policy."""
        exp, theta = fuzzy_reference(self.config.system)
        cfg = self.config
        if cfg.online.start == "uniform":
            x0 = np.random.default_rng(12345).uniform(self.system.x_low, self.system.x_high, (starts, len(self.system.x_low)))
        else:
            x0 = np.array([cfg.evaluation.initial_state], float)
        return float(batched_returns(self.system, exp.q_function(theta).policy, self.reward, x0, cfg.online.episode_s,
                                     cfg.gamma).mean())

    def _compare_approximators(self, rng: np.random.Generator) -> Iterator[Iterate]:
        cfg, s = self.config, self.system
        a = cfg.approximator
        makers = {
            "llr": lambda: LocalLinearRegression(s.x_low, s.x_high, a.k),
            "mlp": lambda: MLP(s.x_low, s.x_high, a.hidden, a.epochs, cfg.seed),
        }
        models = {kind: makers.get(kind, lambda kind=kind: LinearModel(self.make_basis(kind)))
                  for kind in cfg.algorithm.compare}
        x_train = rng.uniform(s.x_low, s.x_high, size=(cfg.samples, len(s.x_low)))
        return function_approximation.run(s, models, x_train, self.validation_points)

    validation_shape = (31, 31)

    @cached_property
    def validation_points(self) -> np.ndarray:
        return self.system.validation_grid(self.validation_shape[0])

    def done(self, it: Iterate) -> bool:
        """The consumer's stopping rule: delta ≤ tol, or max_iter iterates."""
        a = self.config.algorithm
        return (self.is_control and it.delta <= a.tol) or it.k >= a.max_iter

    def q_function(self, theta: np.ndarray) -> QFunction:
        return QFunction(self.basis, theta, self.problem.actions)

    @property
    def is_actor_critic(self) -> bool:
        return self.config.algorithm.name == "actor_critic"

    def policy(self, theta: np.ndarray):
        """The run's deterministic policy: the actor for actor-critic, else greedy in Q̂."""
        if self.is_actor_critic:
            return actor_critic.actor(self.basis, theta, float(self.system.u_low[0]), float(self.system.u_high[0]))
        return self.q_function(theta).policy

    def critic_and_actor(self, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """V̂ and ĥ of actor-critic on the plot grid, as (plot_grid.shape) arrays."""
        c = self.plot_grid.centers
        return (self.basis.features(c) @ theta[:, 0]).reshape(self.plot_grid.shape), \
            self.policy(theta)(c)[:, 0].reshape(self.plot_grid.shape)

    @cached_property
    def goal(self) -> GoalRegion:
        e = self.config.evaluation
        return goal_region(self.system, e.goal_center, e.goal_radius)

    def evaluate(self, theta: np.ndarray, x0=None) -> Rollout:
        """Greedy closed-loop rollout on the numpy model from the lesson's initial state (or x0)."""
        e = self.config.evaluation
        x0 = e.initial_state if x0 is None else x0
        return evaluate(self.system, self.policy(theta), self.reward, x0, e.duration_s,
                        self.config.gamma, self.goal, e.hold_s)

    @cached_property
    def plot_grid(self) -> Grid:
        """Where the page evaluates Q on a 2-D plant: the basis grid itself for interpolation, else a fine grid.
        (Plants of more dimensions are drawn on slices: `slice_grid`.)"""
        if self.config.approximator.type == "interpolation" or len(self.grid.shape) != 2:
            return self.grid
        return Grid(self.system.x_low, self.system.x_high, (61, 41))

    @property
    def default_slice(self) -> Slice:
        n = len(self.system.x_low)
        axes = tuple(getattr(self.system, "roa_axes", (0, 1)))
        values = tuple(float(v) for v in getattr(self.system, "upright", np.zeros(n)))
        return Slice(axes, values)

    def q_on_plot_grid(self, theta: np.ndarray, cut: Slice | None = None) -> np.ndarray:
        """Q̂(x, u_j) on the plot grid (2-D plants) or on a slice (default: `default_slice`), shape (n0, n1, m)."""
        if len(self.system.x_low) == 2:
            return self.q_function(theta)(self.plot_grid.centers).reshape(*self.plot_grid.shape, -1)
        grid, points = slice_grid(self.system, cut or self.default_slice)
        return self.q_function(theta)(points).reshape(*grid.shape, -1)

    def surfaces(self, theta: np.ndarray, cut: Slice | None = None) -> tuple[np.ndarray, np.ndarray]:
        """V = max_u Q and the greedy action index on the plot grid or slice, as 2-D arrays."""
        q = self.q_on_plot_grid(theta, cut)
        return q.max(axis=2), q.argmax(axis=2)

    # -- what the run records ---------------------------------------------------------------
    def evaluate_iterate(self, it: Iterate, x0=None) -> Rollout:
        return self.evaluate(it.theta, x0)

    def record_iterate(self, rec, it: Iterate) -> None:
        pass

    def record_snapshot(self, rec, it: Iterate) -> None:
        """V and the greedy policy as images on a 2-D state space (with their axes and a legend), else Q as a table."""
        if self.is_actor_critic:
            V, h = self.critic_and_actor(it.theta)
            u_lo, u_hi = float(self.system.u_low[0]), float(self.system.u_high[0])
            rec.log_critic_actor(it.k, V, h, u_lo, u_hi)
            record_map_axes(rec, self.system, V.shape, self.default_slice.axes, ("surfaces/V", "surfaces/policy"))
            rec.log_legend(it.k, f"**critic V̂(x)**: viridis, dark violet = {V.min():.4g}, yellow = {V.max():.4g}\n\n"
                                 f"**actor ĥ(x)**: viridis, dark violet = {u_lo:g}, yellow = {u_hi:g} "
                                 f"{self.system.input_units[0]}")
        elif len(self.system.x_low) >= 2:
            V, h = self.surfaces(it.theta)  # on the default slice for plants of more than 2 states
            rec.log_surfaces(it.k, V, h, self.problem.actions)
            record_map_axes(rec, self.system, V.shape, self.default_slice.axes, ("surfaces/V", "surfaces/policy"))
            colors = ", ".join(f"u = {a:g}: #{''.join(f'{c:02x}' for c in to_uint8(col))}"
                               for a, col in zip(self.problem.actions.ravel(), action_colors(self.problem.actions)))
            rec.log_legend(it.k, f"**V = max_u Q** (iteration {it.k}): viridis, dark violet = {V.min():.4g}, "
                                 f"yellow = {V.max():.4g}\n\n**greedy policy**: {colors}")
        else:
            rec.log_table(it.k, "surfaces/Q", it.theta, ["state", "action"])

    def record_final(self, rec, it: Iterate, rollout: Rollout | None = None) -> dict:
        """Extra summary entries: for a plant with a tip (the acrobot), when it first gets above the line and
        for how much of the rollout it stays there."""
        if rollout is None or not hasattr(self.system, "tip_height"):
            return {}
        return {"above_the_line": above_the_line(self.system, rollout)}

    def params(self, it: Iterate | None) -> dict[str, np.ndarray]:
        out = {} if it is None or it.theta is None else {"theta": it.theta}
        if self.is_control:
            if hasattr(self.basis, "centers"):
                out["centers"] = self.basis.centers
            out["actions"] = self.problem.actions
        else:
            out["validation_points"] = self.validation_points
        return out


def record_map_axes(rec, system, shape: tuple[int, int], axes, entities) -> None:
    """The states along a surface image's axes (state axes[0] to the right, axes[1] up), for each image entity."""
    axes = list(axes) if len(system.x_low) > 2 else [0, 1]
    units = getattr(system, "state_units", ("",) * len(system.x_low))
    for entity in entities:
        rec.log_map_axes(entity, (shape[1], shape[0]), [system.state_names[i] for i in axes], [units[i] for i in axes],
                         system.x_low[axes], system.x_high[axes])


def above_the_line(system, rollout: Rollout) -> dict:
    """The acrobot's goals: touch the line one link over the pivot (h > 1), and stay above it."""
    above = system.tip_height(rollout.x[1:]) > 1.0
    first = float(rollout.t[1:][np.argmax(above)]) if above.any() else None
    return {"first_above_s": first, "time_above_fraction": float(above.mean())}


@lru_cache(maxsize=2)
def fuzzy_reference(system_name: str = "pendulum") -> tuple[Experiment, np.ndarray]:
    """The fuzzy-Q-iteration swing-up of problems.md (41 × 21, 5 actions, γ = 0.98), solved to 1e-5: the
    near-optimal reference that the LQR and online lessons compare against."""
    from lab.config import make_config

    cfg = make_config({"system": system_name, "gamma": 0.98, "actions": [-3, -1, 0, 1, 3],
                       "algorithm": {"name": "fuzzy_q_iteration", "tol": 1e-5, "max_iter": 5000},
                       "approximator": {"type": "interpolation", "grid": [41, 21]}})
    exp = Experiment(cfg)
    for it in exp.iterates():
        if exp.done(it):
            return exp, it.theta
    return exp, it.theta


def make_experiment(config: ExperimentConfig):
    """The experiment of a config: the LQR family's, the acrobot's swing-up baseline, or the discrete-action one's."""
    if config.algorithm.name == "energy_swing_up":
        from lab.swing_up_experiment import SwingUpExperiment

        return SwingUpExperiment(config)
    if config.is_lqr:
        from lab.lqr_experiment import LQRExperiment

        return LQRExperiment(config)
    return Experiment(config)
