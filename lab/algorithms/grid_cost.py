"""The curse of dimensionality, measured: what one fuzzy Q-iteration sweep costs as the state space grows.

For a plant of d states and N points per axis the interpolation basis has N^d centers; each of its m·N^d
(center, action) pairs has 2^d interpolation weights in the transition model Φ', and one sweep is

    θ ← R + γ Φ' max_u θ        (m·N^d·2^d multiply-adds, Φ' stored as a sparse matrix).

`measure` builds Φ' for a real plant and times the sweep; `extrapolate` computes the same sizes for a plant too
large to build, from the rates measured on the others. Source: Bellman's "curse of dimensionality" (Dynamic
Programming, 1957); Buşoniu et al. (2010), Sec. 3.6 and 4.2.
"""

import time
from collections.abc import Iterator
from itertools import product
from typing import Annotated, Any

import numpy as np
from pydantic import Field

from lab.algorithms.iterate import Iterate
from lab.algorithms.problem import Problem
from lab.algorithms.q_iteration import bellman_backup_t, transition_model
from lab.approximators import Grid, Interpolation
from lab.common.settings import Settings


class StudySettings(Settings):
    """The curse-of-dimensionality study."""

    section = "study"

    points_per_axis: list[Annotated[int, Field(ge=2, le=401)]] = Field([3, 5, 9, 17, 33], min_length=1, max_length=8,
                                                                       description="grid points per state axis N")
    max_points: int = Field(100_000, ge=100, le=500_000, description="a grid of more than this many points N^d is "
                            "not built (only computed)")


sweep = bellman_backup_t.reference  # type: ignore[attr-defined]  # the lab's own sweep (never a plugged-in one)
ENTRY_BYTES = 12  # a stored weight of Φ': a float64 and its int32 column


def corner_actions(plant) -> np.ndarray:
    """Each input at its low, middle and high value: 3^(number of inputs) discrete actions."""
    levels = [np.linspace(lo, hi, 3) for lo, hi in zip(plant.u_low, plant.u_high)]
    return np.array(list(product(*levels)), float)


def measure(plant, points_per_axis: int, gamma: float = 0.98, sweeps: int = 5) -> dict:
    """Build the basis and Φ' on N^d points of the plant's state box, time the build and the fastest of `sweeps`
    sweeps; the bytes are what Φ', R and two θ hold."""
    d = len(plant.x_low)
    actions = corner_actions(plant)
    problem = Problem(plant, lambda x, u, x_next: -np.sum(x**2, axis=1), gamma, actions)
    t0 = time.perf_counter()
    basis = Interpolation(Grid(plant.x_low, plant.x_high, (points_per_axis,) * d))
    phi_next, R = transition_model(problem, basis)
    build_s = time.perf_counter() - t0
    R_t = np.ascontiguousarray(R.T)
    theta = np.zeros(R_t.shape)
    best = np.inf
    for _ in range(sweeps):
        t = time.perf_counter()
        theta = sweep(theta, phi_next, R_t, gamma)
        best = min(best, time.perf_counter() - t)
    memory = phi_next.data.nbytes + phi_next.indices.nbytes + phi_next.indptr.nbytes + 3 * R.nbytes
    return {"dims": d, "points_per_axis": points_per_axis, "points": basis.n_features, "actions": len(actions),
            "weights_per_row": 2**d, "memory_mb": memory / 2**20, "build_s": build_s, "sweep_ms": 1e3 * best,
            "measured": 1}


def extrapolate(d: int, n_actions: int, points_per_axis: int, seconds_per_weight: float) -> dict:
    """The same sizes, computed: m·N^d·2^d weights of ENTRY_BYTES, swept at the rate measured elsewhere."""
    points = float(points_per_axis) ** d
    weights = n_actions * points * 2.0**d
    return {"dims": d, "points_per_axis": points_per_axis, "points": points, "actions": n_actions,
            "weights_per_row": 2**d, "memory_mb": weights * ENTRY_BYTES / 2**20,
            "sweep_ms": 1e3 * weights * seconds_per_weight, "measured": 0}


def riccati(A, B, Q, R, gamma: float) -> dict:
    """The linear-quadratic answer that needs no grid: the discounted Riccati solution, timed (the best of 5)."""
    from lab.algorithms import lqr

    best = np.inf
    for _ in range(5):
        t = time.perf_counter()
        _, P, _ = lqr.discounted_dlqr(A, B, Q, R, gamma)
        best = min(best, time.perf_counter() - t)
    return {"dims": len(A), "points": 0, "actions": B.shape[1], "memory_mb": P.nbytes / 2**20, "sweep_ms": 1e3 * best,
            "measured": 1}


LEWIS_GRID = (14, 5)  # Lewis's quadrotor loops: n = 14 inputs, N = 5 neurons per axis → N^n ≈ 6·10⁹


def run(plants: dict, points_per_axis: list[int], max_points: int, extrapolated: tuple[str, Any],
        lqr_problem: tuple | None = None, source_grid: tuple[int, int] | None = LEWIS_GRID) -> Iterator[Iterate]:
    """One iterate per (plant, N) row: measured while N^d ≤ max_points, then `extrapolated` (name, plant) computed
    for every N from the measured rate (seconds per stored weight, the slowest measured on the largest grids), then
    the course's own example, `source_grid` (d, N) with the extrapolated plant's actions, computed the same way,
    then that plant's LQR solution (A, B, Q, R, γ of `lqr_problem`), timed."""
    k, rates = 0, []
    for name, plant in plants.items():
        for n in points_per_axis:
            if n ** len(plant.x_low) > max_points:
                continue
            row = measure(plant, n)
            rates.append((row["points"] * row["actions"] * row["weights_per_row"], row["sweep_ms"] / 1e3))
            k += 1
            yield Iterate(k=k, delta=row["sweep_ms"], label=f"{name} {n}^{row['dims']}", diagnostics=row)
    big = sorted(rates)[-3:]  # the largest grids: their rate is the memory-bound one a larger grid would see
    seconds_per_weight = max(t / w for w, t in big)
    name, plant = extrapolated
    m = len(corner_actions(plant))
    for n in points_per_axis:
        k += 1
        row = extrapolate(len(plant.x_low), m, n, seconds_per_weight)
        yield Iterate(k=k, delta=row["sweep_ms"], label=f"{name} {n}^{row['dims']} (computed)", diagnostics=row)
    if source_grid is not None:
        d, n = source_grid
        k += 1
        row = {**extrapolate(d, m, n, seconds_per_weight), "source": 1}
        yield Iterate(k=k, delta=row["sweep_ms"], label=f"Lewis's {n}^{d} (computed)", diagnostics=row)
    if lqr_problem is not None:
        row = riccati(*lqr_problem)
        yield Iterate(k=k + 1, delta=row["sweep_ms"], label=f"{name} LQR (Riccati, no grid)", diagnostics=row)
