"""The algorithms the lab runs: one entry each, the single source of their names.

An entry says what the algorithm is (its family: model-based DP, batch, online, LQR, baseline,
function approximation), what it needs (bases, plants), which view the page shows it with
by default, and how it is started from an experiment's declared inputs (`run(exp, rng)` returns
the generator of Iterates). The config's allowed names, its "did you mean", the cross-field checks
and `lab.experiments.make_experiment` all read these entries.

Adding an algorithm of an existing family: its file in lab/algorithms/ and one `register(...)` line
below (`register` is `ALGORITHMS.add`). Its own options are a `Settings` model beside it, named in the entry's
`settings`: `sections()` collects them and the config (lab/spec/config.py) takes one section per model. A new family: a Family, and its experiment class in lab/experiments/ (one line in its registry).
"""

from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np

from lab.algorithms import (
    actor_critic,
    adp_lqr,
    dqn,
    energy_swing_up,
    fitted_q_iteration,
    function_approximation,
    fuzzy_q_iteration,
    lqr,
    lspi,
    nfq,
    q_iteration,
    reinforce,
    td_control,
)
from lab.algorithms.dqn import NetworkSettings
from lab.algorithms.energy_swing_up import SwingUpSettings
from lab.algorithms.errors import (
    AlgorithmError,
    Diverged,
    NoData,
    NotPersistentlyExciting,
    NotStabilizing,
    Singular,
)
from lab.algorithms.grid_cost import StudySettings
from lab.algorithms.iterate import Iterate
from lab.algorithms.lqr import LQRSettings
from lab.algorithms.mpc import MPCSettings
from lab.algorithms.nmpc import NMPCSettings
from lab.algorithms.online import OnlineSettings, Schedule
from lab.algorithms.optsf import ComparisonSettings
from lab.algorithms.pid import PIDSettings
from lab.algorithms.rl_mpc import RLMPCSettings
from lab.approximators import BASES
from lab.common.names import Registry
from lab.common.settings import Settings
from lab.spec import budget
from lab.systems import PLANTS

GRID_BASES = tuple(BASES)  # every linear basis is built on approximator.grid, one size per state
ONLINE_BASES = ("interpolation", "rbf", "tiles")  # the bases with a one-state fast path (`weights_one`)


@dataclass(frozen=True)
class Needs:
    """A kind of plant an algorithm runs on: a predicate over the plant and the words that say it."""

    words: str
    holds: Callable[[Any], bool]


LINEAR_MODEL = Needs("a plant with a linear model", lambda p: p.linearizable)
LINEAR_PLANT = Needs("a linear plant", lambda p: p.linear)
NONLINEAR_PLANT = Needs("a nonlinear plant (the linear ones are the LQR family's)", lambda p: not p.linear)
TARGET_FUNCTION = Needs("a target function", lambda p: callable(p) and not p.input_names)
ONE_INPUT = Needs("a nonlinear plant of one bounded input with a quadratic reward (the online learners' actions "
                  "are numbers, their reward quadratic)", lambda p: not p.linear and len(p.input_names) == 1
                  and p.u_low is not None and "quadratic" in p.rewards)


def _check_quadratic_reward(config, plant) -> None:
    """The online learners' environment gives the quadratic reward (lab/experiments/q.py: `environment`)."""
    if config.reward.type != "quadratic":
        raise ValueError(f"reward.type: the online learners learn from the quadratic reward (got "
                         f"{config.reward.type!r})")


def no_check(config, plant) -> None:
    """No check of the config beyond the ones every entry has (the default of `Family.check`, `Algorithm.check`)."""


@dataclass(frozen=True)
class Family:
    """What the algorithms of one kind share: their experiment class, the range of γ, the checks of the config."""

    name: str
    experiment: str  # key of lab.experiments.EXPERIMENTS
    gamma_below_one: bool  # γ ∈ [0, 1) (discounted Q-functions); else γ ∈ (0, 1] (the LQR family)
    check: Callable[[Any, Any], None] = no_check
    cost: Callable[[Any, Any], budget.Estimate] = budget.matrix_cost  # what a run may cost, before it starts
    timeline: str = "iteration"  # the recording's timeline: iteration, or episode for online learners
    controls: bool = True  # the run is judged by a closed-loop rollout (not so: fitting a function)
    settings: tuple[type[Settings], ...] = ()  # the options its algorithms share, one config section each


@dataclass(frozen=True)
class Algorithm:
    name: str
    family: Family
    run: Callable[[Any, np.random.Generator], Iterator[Iterate]]  # (experiment, rng) → iterates
    view: str = "state_space"  # the page's default view (lab/ui/views); a lesson may name another
    bases: tuple[str, ...] | None = None  # approximator types it takes (None: any)
    needs: tuple[Needs, ...] = ()
    plants: tuple[str, ...] | None = None  # the plants its lessons are set up for (None: any that meets `needs`)
    check: Callable[[Any, Any], None] = no_check
    doc: str = ""
    experiment: str | None = None  # another experiment class than its family's
    cost: Callable[[Any, Any], budget.Estimate] | None = None  # another estimate than its family's
    remedies: tuple[tuple[type[AlgorithmError], str], ...] = ()  # (error, the config key that can avoid it)
    policy: str = "greedy"  # how an iterate acts: greedy in its Q-function, or "actor" (θ = critic and actor)
    plots: tuple[str, ...] = ()  # the page's extra session charts (e.g. "changes": greedy actions changed)
    iterative: bool = True  # False: one iterate, solved directly (no per-iteration charts on the page)
    settings: tuple[type[Settings], ...] = ()  # its own options beyond its family's, one config section each

    def estimate(self, config, plant) -> budget.Estimate:
        """What a run of this config may cost (memory, time), before it starts."""
        return (self.cost or self.family.cost)(config, plant)

    def remedy(self, err: AlgorithmError) -> str | None:
        """The config key a learner can change to avoid `err` (None if none is known)."""
        return next((key for kind, key in self.remedies if isinstance(err, kind)), None)

    @property
    def experiment_key(self) -> str:
        """The experiment class it runs in: its own, else its family's."""
        return self.experiment or self.family.experiment

    def validate(self, config, plant) -> None:
        """Raise ValueError, naming the config key, when the config does not fit this algorithm and its plant."""
        if self.plants is not None and config.system not in self.plants:
            raise ValueError(f"algorithm.name: {self.name} runs on {either(self.plants)} (got system "
                             f"{config.system})")
        for need in self.needs:
            if not need.holds(plant):
                raise ValueError(f"algorithm.name: {self.name} needs {need.words}, not {config.system}")
        if self.bases is not None and config.approximator.type not in self.bases:
            raise ValueError(f"approximator.type: {self.name} needs {either(self.bases)} "
                             f"(got {config.approximator.type})")
        if self.family.gamma_below_one and config.gamma >= 1:
            raise ValueError(f"gamma: must be below 1 for {self.name} (got {config.gamma})")
        if not self.family.gamma_below_one and config.gamma <= 0:
            raise ValueError(f"gamma: must be in (0, 1] for the LQR family (got {config.gamma})")
        if config.evaluation.reference and (self.experiment_key != "q" or self.policy != "greedy"
                                            or len(plant.x_low) != 2):
            raise ValueError(f"evaluation.reference: the exact Q* is for the greedy Q-function lessons on a plant "
                             f"of 2 states (not {self.name} on {config.system})")
        self.family.check(config, plant)
        self.check(config, plant)
        budget.check(self.estimate(config, plant))


def either(names) -> str:
    """'a', 'a or b', 'a, b or c'."""
    names = list(names)
    return names[0] if len(names) == 1 else f"{', '.join(names[:-1])} or {names[-1]}"


ALGORITHMS = Registry("algorithm")  # algorithm.name → its Algorithm entry
register = ALGORITHMS.add


def sections() -> tuple[tuple[str, type[Settings]], ...]:
    """(section, model) of every settings model the registered algorithms and their families declare, in the order
    they were registered, each once. ValueError if two models claim one section."""
    found: dict[str, type[Settings]] = {}
    for entry in ALGORITHMS.values():
        for model in entry.family.settings + entry.settings:
            if found.setdefault(model.section, model) is not model:
                raise ValueError(f"settings section {model.section!r} is claimed by {found[model.section].__name__} "
                                 f"and {model.__name__} ({entry.name})")
    return tuple(found.items())


# -- the families' checks -------------------------------------------------------------------
def _check_state_box(config, plant) -> None:
    """Starts and goals where the plant can be: within its state box widened by the box's width on each side
    (so 1e308 is refused, a start a little outside the plotted box is not); goal half-widths up to the box's width."""
    e, n = config.evaluation, len(plant.state_names)
    for name in ("initial_state", "goal_center", "goal_radius"):
        if len(getattr(e, name)) != n:
            raise ValueError(f"evaluation.{name} needs {n} values for {config.system}")
    width = plant.x_high - plant.x_low
    low, high = plant.x_low - width, plant.x_high + width
    for name, values in (("initial_state", e.initial_state), ("goal_center", e.goal_center)):
        x = np.array(values)
        if np.any(x < low) | np.any(x > high):
            box = ", ".join(f"[{a:.3g}, {b:.3g}]" for a, b in zip(low, high))
            raise ValueError(f"evaluation.{name}: each state must lie in {box} for {config.system}, got {values}")
    if np.any(np.array(e.goal_radius) > width):
        raise ValueError(f"evaluation.goal_radius: half-widths at most the state box's width "
                         f"{[float(f'{w:.3g}') for w in width]} for {config.system}, got {e.goal_radius}")


def _check_reward(config, plant) -> None:
    n = len(plant.state_names)
    if plant.rewards and config.reward.type not in plant.rewards:
        raise ValueError(f"reward.type {config.reward.type!r} unknown for {config.system}; allowed: "
                         f"{list(plant.rewards)}")
    if config.reward.type == "quadratic" and len(config.reward.q) != n:
        raise ValueError(f"reward.q needs {n} weights for {config.system}, got {config.reward.q}")


def _check_grid_actions_reward(config, plant) -> None:
    """Q-function families: a basis grid per state, actions inside the plant's input range, the reward it names."""
    n = len(plant.state_names)
    if config.approximator.type in GRID_BASES and len(config.approximator.grid) != n:
        raise ValueError(f"approximator.grid needs {n} sizes for {config.system}, got {config.approximator.grid}")
    _check_actions_reward(config, plant)


def _check_actions_reward(config, plant) -> None:
    if plant.u_low is not None:
        lo, hi = float(plant.u_low[0]), float(plant.u_high[0])
        bad = [a for a in config.actions if not lo <= a <= hi]
        if bad:
            raise ValueError(f"actions must lie in [{lo:g}, {hi:g}] for {config.system}, got {bad}")
        if len(set(config.actions)) != len(config.actions):
            raise ValueError(f"actions must be distinct, got {config.actions}")
        _check_state_box(config, plant)
    _check_reward(config, plant)


def _check_lqr(config, plant) -> None:
    """The LQR family: Q = diag(reward.q) of the plant's size, R > 0, K₀ and k of the right shapes."""
    n, m = len(plant.state_names), len(plant.input_names)
    if len(config.reward.q) != n:
        raise ValueError(f"reward.q needs {n} weights for {config.system}, got {config.reward.q}")
    if config.reward.r <= 0:
        raise ValueError(f"reward.r: LQR needs R > 0 (got {config.reward.r})")
    c = config.lqr
    if c.initial_gain and len(c.initial_gain) != m * n:
        raise ValueError(f"lqr.initial_gain needs {m} × {n} = {m * n} values for {config.system}, "
                         f"got {len(c.initial_gain)}")
    if c.k is not None and (m, n) != (1, 1):
        raise ValueError(f"lqr.k is for a plant with one state and one input; {config.system} has {n} and {m}")
    _check_state_box(config, plant)


def _check_goal_and_reward(config, plant) -> None:
    _check_reward(config, plant)
    _check_state_box(config, plant)


DP = Family("dp", "q", True, _check_grid_actions_reward, budget.dp_cost)
BATCH = Family("batch", "q", True, _check_grid_actions_reward, budget.batch_cost)
ONLINE = Family("online", "q", True, _check_grid_actions_reward, budget.online_cost, timeline="episode",
                settings=(OnlineSettings,))
APPROXIMATION = Family("approximation", "approximation", True, _check_grid_actions_reward, budget.approximation_cost,
                       controls=False)
LQR = Family("lqr", "lqr", False, _check_lqr, settings=(LQRSettings,))
BASELINE = Family("baseline", "swing_up", True, _check_goal_and_reward, settings=(SwingUpSettings,))


def _check_study(config, plant) -> None:
    n = len(plant.state_names)
    if len(config.reward.q) != n:
        raise ValueError(f"reward.q needs {n} weights for {config.system}'s LQR, got {config.reward.q}")
    if config.reward.r <= 0:
        raise ValueError(f"reward.r: the LQR needs R > 0 (got {config.reward.r})")


STUDY = Family("study", "study", True, _check_study, budget.study_cost, controls=False, settings=(StudySettings,))
def _check_mpc(config, plant) -> None:
    if len(config.reward.q) != len(plant.state_names):
        raise ValueError(f"reward.q needs {len(plant.state_names)} weights for {config.system}, got {config.reward.q}")
    if config.reward.r <= 0:
        raise ValueError(f"reward.r: MPC's QP needs R > 0 (got {config.reward.r})")
    _check_state_box(config, plant)


MPC_FAMILY = Family("mpc", "mpc", False, _check_mpc, budget.mpc_cost, controls=False,  # its run is the closed loop
                    settings=(MPCSettings,))
PID_FAMILY = Family("pid", "pid", False, cost=budget.pid_cost, controls=False,  # its run is a step response
                    settings=(PIDSettings,))
NETWORK = Family("network", "network", True, _check_actions_reward, budget.dqn_cost, timeline="episode",
                 settings=(NetworkSettings, OnlineSettings))


def _td_schedules(exp) -> dict:
    o = exp.config.online
    return {"alpha": Schedule(o.alpha, o.alpha_decay), "epsilon": Schedule(o.epsilon, o.epsilon_decay, o.epsilon_min)}


def _learner(exp, rng) -> dict:
    c = exp.config.lqr
    return dict(gamma=exp.config.gamma, noise=c.noise, samples=c.samples_per_iter, state_scale=c.state_scale, rng=rng)


def _reinforce(exp, rng):
    o = exp.config.online
    return reinforce.run(exp.system.step, exp.reward, exp.episode_starts, exp.initial_gain,
                         int(round(o.episode_s / exp.system.dt)), exp.config.gamma, o.sigma, o.alpha, o.batch, rng,
                         o.baseline)


def _swing_up(exp, rng):
    s = exp.config.swing_up
    return energy_swing_up.run(exp.system, np.diag(s.q), s.r * np.eye(1), **exp.gains)


register(Algorithm("q_iteration", DP, lambda e, rng: q_iteration.run(e.problem, e.basis), bases=("tabular",),
                   doc="Q-iteration on a finite MDP (the cleaning robot)"))
register(Algorithm("fuzzy_q_iteration", DP,
                   lambda e, rng: fuzzy_q_iteration.run(e.problem, e.basis, tol=e.config.algorithm.tol),
                   bases=("interpolation",), needs=(NONLINEAR_PLANT,),
                   doc="fuzzy (interpolated) Q-iteration on a grid of triangular basis functions"))
register(Algorithm("fitted_q_iteration", BATCH,
                   lambda e, rng: fitted_q_iteration.run(e.problem, e.basis, e.transitions(rng),
                                                         ridge=e.config.algorithm.ridge),
                   bases=GRID_BASES, needs=(NONLINEAR_PLANT,), remedies=((NoData, "samples"),),
                   doc="fitted Q-iteration on sampled transitions"))
register(Algorithm("lspi", BATCH, lambda e, rng: lspi.run(e.problem, e.basis, e.transitions(rng)),
                   bases=GRID_BASES, needs=(NONLINEAR_PLANT,), remedies=((NoData, "samples"),), plots=("changes",),
                   doc="least-squares policy iteration (LSTD-Q)"))
register(Algorithm("function_approximation", APPROXIMATION,
                   lambda e, rng: function_approximation.run(e.system, e.models(), e.training_points(rng),
                                                             e.validation_points, e.other_draws(rng)),
                   view="approximation", needs=(TARGET_FUNCTION,), doc="approximators compared on a target function"))
register(Algorithm("q_learning", ONLINE,
                   lambda e, rng: td_control.q_learning(e.environment, e.basis, e.problem.actions, e.config.gamma,
                                                        rng=rng, replay_batch=e.config.online.replay_batch
                                                        if e.config.online.replay else 0, **_td_schedules(e)),
                   view="online", bases=ONLINE_BASES, needs=(ONE_INPUT,), check=_check_quadratic_reward,
                   doc="approximate Q-learning"))
register(Algorithm("sarsa", ONLINE,
                   lambda e, rng: td_control.sarsa(e.environment, e.basis, e.problem.actions, e.config.gamma,
                                                   rng=rng, replay_batch=e.config.online.replay_batch
                                                   if e.config.online.replay else 0, **_td_schedules(e)),
                   view="online", bases=ONLINE_BASES, needs=(ONE_INPUT,), check=_check_quadratic_reward,
                   doc="approximate SARSA"))
register(Algorithm("actor_critic", ONLINE,
                   lambda e, rng: actor_critic.run(e.environment, e.basis, e.config.gamma,
                                                   Schedule(e.config.online.alpha_critic),
                                                   Schedule(e.config.online.alpha_actor), e.config.online.sigma, rng),
                   view="actor_critic", bases=("rbf",), needs=(ONE_INPUT,), check=_check_quadratic_reward,
                   policy="actor",
                   doc="actor-critic with a Gaussian policy on normalized RBFs"))
register(Algorithm("lqr", LQR, lambda e, rng: e.solution(), view="lqr", needs=(LINEAR_MODEL,), iterative=False,
                   doc="the discounted Riccati solution"))
register(Algorithm("riccati_vi", LQR, lambda e, rng: lqr.value_iteration(e.A, e.B, e.Q, e.R, e.config.gamma),
                   view="lqr", needs=(LINEAR_MODEL,), doc="Riccati value iteration"))
register(Algorithm("riccati_pi", LQR,
                   lambda e, rng: lqr.policy_iteration(e.A, e.B, e.Q, e.R, e.initial_gain, e.config.gamma),
                   view="lqr", needs=(LINEAR_MODEL,), remedies=((NotStabilizing, "lqr.initial_gain"),),
                   doc="Riccati policy iteration (Hewer)"))
register(Algorithm("riccati_vi_vs_pi", LQR, lambda e, rng: e.vi_vs_pi(), view="lqr", needs=(LINEAR_MODEL,),
                   remedies=((NotStabilizing, "lqr.initial_gain"),), doc="Riccati value and policy iteration side by side"))
register(Algorithm("lqr_q_learning", LQR,
                   lambda e, rng: adp_lqr.q_policy_iteration(e.measure, e.n, e.m, e.initial_gain, **_learner(e, rng)),
                   view="lqr", needs=(LINEAR_MODEL, LINEAR_PLANT), cost=budget.lqr_learner_cost,
                   remedies=((NotPersistentlyExciting, "lqr.noise"), (Singular, "lqr.initial_gain"),
                             (NotStabilizing, "lqr.initial_gain")),
                   doc="model-free Q-learning for LQR (Bradtke)"))
register(Algorithm("lqr_q_value_iteration", LQR, lambda e, rng: e.q_value_iteration(rng), view="lqr",
                   needs=(LINEAR_MODEL, LINEAR_PLANT), cost=budget.lqr_learner_cost,
                   remedies=((NotPersistentlyExciting, "lqr.noise"), (Singular, "lqr.noise")),
                   doc="model-free Q-function value iteration for LQR (action-dependent HDP): no stabilizing gain"))
register(Algorithm("hdp", LQR,
                   lambda e, rng: adp_lqr.hdp(e.measure, e.B, actor_steps=e.config.lqr.actor_steps,
                                              **_learner(e, rng)),
                   view="lqr", needs=(LINEAR_MODEL, LINEAR_PLANT), cost=budget.hdp_cost,
                   remedies=((AlgorithmError, "lqr.noise"),), doc="heuristic dynamic programming"))
register(Algorithm("reinforce", LQR, _reinforce, view="lqr", needs=(LINEAR_MODEL, LINEAR_PLANT),
                   cost=budget.policy_gradient_cost, remedies=((Diverged, "online.alpha"),), settings=(OnlineSettings,),
                   doc="REINFORCE on a Gaussian linear policy"))
register(Algorithm("grid_cost", STUDY, lambda e, rng: e.rows(), view="curse", needs=(LINEAR_MODEL,),
                   doc="the curse of dimensionality: grids measured and computed beside the LQR solution"))
register(Algorithm("mpc", MPC_FAMILY, lambda e, rng: e.receding_horizon(), view="mpc", needs=(LINEAR_PLANT,),
                   doc="linear MPC: the horizon's QP solved by OSQP at every step (receding horizon)"))
def _check_nmpc(config, plant) -> None:
    hold = config.nmpc.period / plant.dt
    if abs(hold - round(hold)) > 1e-9:
        raise ValueError(f"nmpc.period: must be a multiple of {config.system}'s sampling time {plant.dt:g} s "
                         f"(got {config.nmpc.period:g})")


register(Algorithm("nmpc", MPC_FAMILY, lambda e, rng: e.receding_horizon(), view="nmpc", plants=("pendulum",),
                   experiment="nmpc", cost=budget.nmpc_cost, check=_check_nmpc, settings=(NMPCSettings,),
                   doc="nonlinear MPC: multiple shooting in CasADi, IPOPT at every control period"))
register(Algorithm("pid", PID_FAMILY, lambda e, rng: e.responses(), view="pid", plants=("pendulum", "cart"),
                   doc="P, PI and PID with the actuator's limit and anti-windup: step responses, python-control's "
                       "margins"))
register(Algorithm("rl_mpc", MPC_FAMILY, lambda e, rng: e.learn(rng), view="rl_mpc", plants=("oscillating_masses",),
                   experiment="rl_mpc", cost=budget.rl_mpc_cost, settings=(RLMPCSettings,),
                   doc="MPC with the horizon 1 and a terminal value learned by LSTD from closed-loop data"))
register(Algorithm("dqn", NETWORK, lambda e, rng: dqn.run(e.system, e.task, e.settings, rng), view="network",
                   plants=("cartpole",), doc="deep Q-network: replay memory, target network, ε-greedy (Mnih 2015)"))
register(Algorithm("nfq", NETWORK, lambda e, rng: nfq.run(e.system, e.task, e.settings, rng), view="network",
                   plants=("wheeled_pendulum",), cost=budget.nfq_cost, doc="neural fitted Q-iteration (Riedmiller 2005)"))
register(Algorithm("lqr_optsf_nfq", NETWORK, lambda e, rng: nfq.run(e.system, e.task, e.settings, rng),
                   view="wheeled", plants=("wheeled_pendulum",), experiment="wheeled", cost=budget.comparison_cost,
                   settings=(ComparisonSettings,),
                   doc="the wheeled pendulum's study: LQR, optSF and NFQ on one cost table"))
register(Algorithm("energy_swing_up", BASELINE, _swing_up, view="acrobot_design", plants=("acrobot",),
                   doc="the acrobot's energy-based swing-up with an LQR catch (Spong)"))


def estimate(config) -> budget.Estimate:
    """What a run of this config may cost (memory, time), as its algorithm's entry estimates it."""
    return ALGORITHMS[config.algorithm.name].estimate(config, PLANTS[config.system]())
