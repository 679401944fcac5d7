"""Plant figures of this machine: numpy model vs MuJoCo steps per second for every plant, and interpolated value
iteration on the acrobot's 4-D grid (grid size, sweeps, wall time, memory).

    python benchmarks/plants.py

numpy rows: one `step` call on one state (what an online learner pays), and on a batch of 4096 states
(what value iteration and the region-of-attraction maps pay, per state). MuJoCo rows: `MujocoPlant.step`
(mj_step over the sample's substeps, plus the state read by joint names), one plant.
"""

import time
import tracemalloc

import numpy as np
from timing import rate

from lab.algorithms import fuzzy_q_iteration
from lab.approximators import Grid, Interpolation
from lab.problem import Problem
from lab.sim import MujocoPlant
from lab.systems import PLANTS


def acrobot_value_iteration(shape=(15, 15, 11, 11), gamma=0.99, tol=0.01):
    p = PLANTS["acrobot"]()
    problem = Problem(p, p.reward("height"), gamma, np.array([[-1.0], [0.0], [1.0]]))
    tracemalloc.start()
    t0 = time.perf_counter()
    basis = Interpolation(Grid(p.x_low, p.x_high, shape))
    for it in fuzzy_q_iteration.run(problem, basis):
        if it.delta <= tol:
            break
    seconds = time.perf_counter() - t0
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return basis.n_features, it.k, seconds, peak


def main() -> None:
    print(f"{'plant':18s} {'numpy 1 state':>14s} {'numpy per state, batch 4096':>28s} {'MuJoCo':>10s}   steps/s")
    for name, cls in PLANTS.items():
        p = cls()
        if p.mujoco is None:
            continue
        x = np.asarray(p.upright, float)[None] + 0.01
        u = p.u_eq[None]
        X, U = np.repeat(x, 4096, axis=0), np.repeat(u, 4096, axis=0)
        one = rate(lambda: p.step(x, u))
        batch = rate(lambda: p.step(X, U)) * 4096
        sim = MujocoPlant(p)
        sim.set_state(x[0])
        mj = rate(lambda: sim.step(u[0]))
        print(f"{name:18s} {one:14.0f} {batch:28.0f} {mj:10.0f}")
    points, sweeps, seconds, peak = acrobot_value_iteration()
    print(f"\nacrobot interpolated value iteration, 15×15×11×11 = {points} points × 3 torques, γ = 0.99, height reward: "
          f"{sweeps} sweeps to δ ≤ 0.01 in {seconds:.1f} s ({1e3 * seconds / sweeps:.1f} ms/sweep incl. setup), "
          f"peak traced memory {peak / 2**20:.0f} MiB")


if __name__ == "__main__":
    main()
