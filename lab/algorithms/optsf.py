"""optSF: an optimal state feedback learned by imitation (the course's wheeled-pendulum study).

1. Optimal trajectories: from N starts x₀ drawn uniformly in a box, the BVP of Pontryagin's conditions over
   [0, t_f] (lab/algorithms/pontryagin.py), sampled every 10 ms: pairs (x(t), u*(t)).
2. Regression: a small MLP û(x) (one hidden layer of ReLU units, a linear output) fitted to the pairs by least
   squares, 10 % held out, trained until the held-out mean squared error is below a target.
The feedback û(x) then acts in closed loop from any state, also from starts none of the trajectories began at.
"""

from dataclasses import dataclass

import numpy as np
from pydantic import Field

from lab.algorithms import pontryagin
from lab.approximators.mlp import MLP
from lab.common.settings import Settings, Weight


class ComparisonSettings(Settings):
    """The wheeled pendulum's study: LQR, optSF and NFQ on one cost table (lab/experiments/wheeled.py)."""

    section = "comparison"

    t_f: float = Field(2.0, gt=0, le=20, description="horizon of the cost table's J = x(t_f)ᵀSx(t_f) + ∫ xᵀQx + "
                       "Ru² dt, s")
    terminal: list[Weight] = Field([8.7, 8.7, 4.0, 3.0], min_length=4, max_length=4,
                                   description="diagonal of the terminal weight S")
    trajectories: int = Field(100, ge=1, le=2000, description="optimal trajectories optSF learns from")
    trajectory_s: float = Field(3.0, gt=0, le=20, description="horizon of each optimal trajectory, s")
    hidden: int = Field(20, ge=1, le=200, description="ReLU units of optSF's MLP")
    curve_seeds: int = Field(0, ge=0, le=20, description="NFQ's learning curve averaged over this many seeds (seed, "
                             "seed + 1, …), the source's Fig. 6; computed on the workers and kept on disk (0: off)")
    bvp_input_limit: bool = Field(False, description="optSF's optimal trajectories: u bounded by ±ū inside the "
                                  "boundary-value problem (Pontryagin's minimum principle); false: the unconstrained "
                                  "stationarity condition u* = −R⁻¹gᵀλ/2, as the source (the plant still saturates)")
    feedback_hold_ms: float = Field(0.0, ge=0, le=50, description="LQR's and optSF's feedback in the cost table: 0 "
                                    "evaluates it continuously (at every RK4 stage, as the source), else recomputed "
                                    "every this many ms and held (a sampled controller)")



@dataclass(frozen=True)
class Dataset:
    x: np.ndarray  # (M, n) states on the optimal trajectories
    u: np.ndarray  # (M,) the optimal inputs there
    solved: int
    failed: int  # starts whose BVP did not converge (left out)


def optimal_dataset(problem: pontryagin.OptimalProblem, starts: np.ndarray, lqr_gain, riccati,
                    sample_dt: float = 0.01) -> Dataset:
    """The optimal trajectories from each start, sampled every sample_dt."""
    samples = int(round(problem.t_f / sample_dt)) + 1
    xs, us, failed = [], [], 0
    for x0 in starts:
        traj = pontryagin.optimal_trajectory(problem, x0, lqr_gain, riccati, samples=samples)
        if traj is None:
            failed += 1
            continue
        xs.append(traj.x)
        us.append(traj.u)
    if not xs:
        return Dataset(np.empty((0, len(lqr_gain.ravel()))), np.empty(0), 0, failed)
    return Dataset(np.concatenate(xs), np.concatenate(us), len(xs), failed)


def merge(parts: list[Dataset]) -> Dataset:
    """The datasets of several groups of starts as one (in their order)."""
    kept = [d for d in parts if d.solved]
    x = np.concatenate([d.x for d in kept]) if kept else np.empty((0, 0))
    u = np.concatenate([d.u for d in kept]) if kept else np.empty(0)
    return Dataset(x, u, sum(d.solved for d in parts), sum(d.failed for d in parts))


def fit_state_feedback(data: Dataset, low, high, seed: int = 0, hidden: int = 20, target_mse: float = 1e-3,
                       epochs_per_round: int = 25, max_epochs: int = 500) -> tuple[MLP, float]:
    """û(x): the MLP (4 → hidden ReLU → 1) refitted with more epochs until its mean squared error on the held-out
    10 % is below target_mse (or max_epochs); returns it with that error."""
    rng = np.random.default_rng(seed)
    order = rng.permutation(len(data.u))
    held, train = order[: len(order) // 10], order[len(order) // 10:]
    epochs, mse = epochs_per_round, np.inf
    while True:
        model = MLP(low, high, hidden=hidden, epochs=epochs, seed=seed, activation="relu").fit(data.x[train],
                                                                                             data.u[train])
        mse = float(np.mean((model(data.x[held]) - data.u[held]) ** 2))
        if mse < target_mse or epochs >= max_epochs:
            return model, mse
        epochs *= 2
