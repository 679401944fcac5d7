"""What every experiment shares: the plant, the reward, the goal and the closed-loop evaluation.

An experiment turns a validated ExperimentConfig into the pure objects that run it. `Run`
(lab/runs/runner.py) drives it through this interface, the same for the headless CLI and the page:
`iterates()` → `done(it)` → `record_iterate` / `record_snapshot` (at scheduled iterates) →
`evaluate_iterate` → `record_final` → `params`.
"""

from collections.abc import Callable, Iterator
from dataclasses import dataclass
from functools import cached_property
from typing import ClassVar, Protocol

import numpy as np

from lab.algorithms.evaluation import GoalRegion, Rollout, evaluate_many, goal_region
from lab.algorithms.iterate import Iterate
from lab.approximators import Grid
from lab.experiments import viewer
from lab.spec.config import ExperimentConfig
from lab.systems import PLANTS

SLICE_SHAPE = (41, 41)


class Jobs(Protocol):
    """Independent calls spread over processes: `jobs(fn, arg_tuples, timeout)` is `[fn(*a) for a in arg_tuples]`,
    in order, over `size` processes. An experiment is given one (the page's executor, `lab run`'s own pool, or
    `serial_jobs`) and never starts processes itself: the executor is a layer above it."""

    @property
    def size(self) -> int:
        """The processes the calls are spread over."""
        ...

    def __call__(self, fn: Callable, arg_tuples: list[tuple], timeout: float | None = None) -> list: ...


class SerialJobs:
    """The calls one after another, here (a run inside a worker, a test)."""

    @property
    def size(self) -> int:
        """One process: this one."""
        return 1

    def __call__(self, fn: Callable, arg_tuples: list[tuple], timeout: float | None = None) -> list:
        return [fn(*args) for args in arg_tuples]


serial_jobs = SerialJobs()


@dataclass(frozen=True)
class Slice:
    """A 2-D cut through a state space: `axes` vary over their bounds, the other states stay at `values`."""

    axes: tuple[int, int]
    values: tuple[float, ...]


def default_slice(system) -> Slice:
    """The plant's map axes (`roa_axes`) through its equilibrium (`upright`)."""
    return Slice(tuple(system.roa_axes), tuple(float(v) for v in system.upright))


def slice_grid(system, cut: Slice, shape: tuple[int, int] = SLICE_SHAPE) -> tuple[Grid, np.ndarray]:
    """A 2-D grid over the slice's two axes, and its points in the full state space (other states fixed)."""
    axes = list(cut.axes)
    grid = Grid(system.x_low[axes], system.x_high[axes], shape)
    points = np.tile(np.array(cut.values, float), (grid.size, 1))
    points[:, axes] = grid.centers
    return grid, points


def record_map_axes(rec, system, shape: tuple[int, int], axes, entities) -> None:
    """The states along a surface image's axes (state axes[0] to the right, axes[1] up), for each image entity,
    once: named just outside the image in its pixel frame (Rerun draws a label under its point), state 0's range
    under it, state 1's above it."""
    axes = list(axes) if len(system.x_low) > 2 else [0, 1]

    def axis(i: int, direction: str) -> str:
        unit = system.state_units[i]
        unit = f" {unit}" if unit and unit != "–" else ""
        return f"{system.state_names[i]}: {float(system.x_low[i]):.3g} → {float(system.x_high[i]):.3g}{unit} ({direction})"

    h, w = shape[1], shape[0]
    pad = 0.04 * max(h, w)
    for entity in entities:
        if rec.first(f"{entity}/axes"):
            rec.points2d(f"{entity}/axes", None, [[w / 2, h + pad], [w / 2, -4 * pad]], colors=[[0, 0, 0]] * 2,
                         labels=[axis(axes[0], "left to right"), axis(axes[1], "bottom to top")])


Q_LAYOUT = viewer.row(  # the Q family's and the default: convergence, the surfaces, the plant
    viewer.column(viewer.log_series("/convergence/log10_delta", "δ per iteration"),
                  viewer.series("/convergence/return", "return of the greedy policy"),
                  viewer.rollout("final greedy rollout")),
    viewer.column(viewer.picture("/surfaces/V", "V = max_u Q"), viewer.picture("/surfaces/policy", "greedy policy"),
                  viewer.picture("/surfaces/policy_colours", "the greedy policy's colours"),
                  viewer.text("/surfaces/legend", "legend"), shares=(3, 3, 1.5, 1)),
    viewer.plant("plant: the final rollout's path (red); it moves on sim_time"))


@dataclass(eq=False)
class Experiment:
    """The base of every family's experiment; subclasses give `iterates` and what they record."""

    config: ExperimentConfig

    # Declared features, with their defaults; a family that has one says so.
    discrete_problem: ClassVar[bool] = False  # `problem`: a discrete-action Problem (the Q family)

    @property
    def is_actor_critic(self) -> bool:
        """The iterate's θ holds a critic and an actor, not a Q-function."""
        return False

    @property
    def comparison(self):
        """The run measured against its problem's exact Q* (lab/experiments/exact.py), where it is."""
        return None
    layout: ClassVar[viewer.Split] = Q_LAYOUT  # what the viewer shows first (lab/experiments/viewer.py)

    @property
    def is_control(self) -> bool:
        """The run is judged by a closed-loop rollout (not so for fitting a function)."""
        return self.config.spec.family.controls

    @cached_property
    def system(self):
        return PLANTS[self.config.system]()

    @cached_property
    def reward(self):
        r = self.config.reward
        return self.system.reward(r.type, q=r.q, r=r.r)

    @cached_property
    def goal(self) -> GoalRegion:
        e = self.config.evaluation
        return goal_region(self.system, e.goal_center, e.goal_radius)

    @property
    def default_slice(self) -> Slice:
        """The plane of the maps through `upright` (all of a 2-state plant)."""
        return default_slice(self.system)

    def prepare(self, jobs: Jobs = serial_jobs) -> None:
        """Work the run needs that may be spread over processes (`jobs`), done before a headless run starts (`lab
        run`; a run inside a worker does it itself, serially, if at all). Nothing for most experiments."""

    def iterates(self) -> Iterator[Iterate]:
        """A fresh generator of the configured algorithm's iterates, from its registry entry."""
        return self.config.spec.run(self, np.random.default_rng(self.config.seed))

    def done(self, it: Iterate) -> bool:
        """The consumer's stopping rule: delta ≤ tol, or max_iter iterates."""
        a = self.config.algorithm
        return (self.is_control and it.delta <= a.tol) or it.k >= a.max_iter

    def stop_reason(self, it: Iterate, ended: bool = False) -> tuple[str, str]:
        """(state, why): the page's word for a run that stopped at `it` and why, in words (`ended`: the algorithm's
        generator ran out). summary.json's `stopped_by`."""
        a, spec = self.config.algorithm, self.config.spec
        if not spec.iterative:
            return "converged", f"solved directly in one step ({spec.doc}): nothing to iterate"
        if self.is_control and it.delta <= a.tol:
            return "converged", f"δ = {it.delta:.3g} ≤ algorithm.tol = {a.tol:g} at iteration {it.k}"
        end = self.natural_end()
        if end is not None and it.k >= end[0] and end[0] <= a.max_iter:
            return "done", f"all {end[0]} {end[1]}"
        if ended:
            return "converged", f"the algorithm ran to its own end at iteration {it.k}"
        if it.k >= a.max_iter:
            return "stopped (max_iter)", f"the iteration limit: algorithm.max_iter = {a.max_iter}"
        return "done", f"the lesson's stopping rule, at iteration {it.k}"

    def natural_end(self) -> tuple[int, str] | None:
        """(n, what they are) for an experiment whose run is n iterates of its own (an MPC's steps, PID's
        controllers), else None."""
        return None

    def controller(self, it: Iterate):
        """The closed-loop policy x ↦ u of an iterate."""
        raise NotImplementedError

    def controllers(self, its: list[Iterate]):
        """The closed-loop policies of several iterates as one map, row s of the states under iterate s."""
        policies = [self.controller(it) for it in its]
        if len(policies) == 1:
            return policies[0]
        return lambda x: np.concatenate([np.atleast_2d(h(x[s : s + 1])) for s, h in enumerate(policies)])

    def evaluate_iterates(self, its: list[Iterate], x0=None) -> list[Rollout]:
        """Each iterate's closed-loop rollout on the numpy model from the lesson's initial state (or x0), all
        stepped at once: a run's snapshot iterates cost one rollout's Python steps, not one each."""
        e = self.config.evaluation
        x0 = np.asarray(e.initial_state if x0 is None else x0, float)
        return evaluate_many(self.system, self.controllers(its), self.reward, np.tile(x0, (len(its), 1)),
                             e.duration_s, self.config.gamma, self.goal, e.hold_s)

    def evaluate_iterate(self, it: Iterate, x0=None) -> Rollout:
        """The iterate's closed-loop rollout on the numpy model from the lesson's initial state (or x0)."""
        return self.evaluate_iterates([it], x0)[0]

    # -- what the run records ---------------------------------------------------------------
    def record_iterate(self, rec, it: Iterate) -> None:
        """What the recording holds of every iterate beyond δ and the diagnostics (the family's matrices, tables);
        nothing by default."""
        pass

    def record_snapshot(self, rec, it: Iterate) -> None:
        """What the recording holds of a snapshot iterate (the surfaces and maps); nothing by default."""
        pass

    def compare_to_reference(self, rec, it: Iterate) -> dict[str, float]:
        """A snapshot's distances to the exact reference, recorded and returned for the history ({} without one)."""
        return {}

    def record_final(self, rec, it: Iterate, rollout: Rollout | None = None) -> dict:
        """Extra summary entries: what the plant says about the final rollout (the acrobot: above the line)."""
        return {} if rollout is None else self.system.summary_of(rollout.t, rollout.x)

    def params(self, it: Iterate | None) -> dict[str, np.ndarray]:
        """params.npz's arrays for the last iterate (θ and the basis's centres, K and P, a network's weights, …)."""
        return {}

    def named_parameters(self, it: Iterate) -> dict[str, list]:
        """An iterate's parameters by the names the course material gives them, for summary.json's `iterates`
        (what a lesson's source entries read: lab/spec/sources.py)."""
        named = {"theta": it.theta, "P": it.P, "K": it.K}
        return {name: np.asarray(v).tolist() for name, v in named.items() if v is not None}
