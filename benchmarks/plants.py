"""Plant figures of this machine: numpy model vs MuJoCo steps per second for every plant, and interpolated value
iteration on the acrobot's 4-D grid (grid size, sweeps, wall time, memory).

    python benchmarks/plants.py

numpy rows: one `step` call on one state (what an online learner pays), and on a batch of 4096 states
(what value iteration and the region-of-attraction maps pay, per state). MuJoCo rows: `MujocoPlant.step`
(mj_step over the sample's substeps, plus the state read by joint names), one plant.
"""

import multiprocessing
import resource
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np
from timing import rate

from lab.algorithms import fuzzy_q_iteration
from lab.algorithms.problem import Problem
from lab.approximators import Grid, Interpolation
from lab.sim import MujocoPlant
from lab.systems import PLANTS


def acrobot_value_iteration(shape=(15, 15, 11, 11), gamma=0.99, tol=0.01, compiled=True):
    """(points, sweeps, seconds, MiB): interpolated value iteration to δ ≤ tol, and the resident memory the run
    added to this process (its peak RSS over what the process held before)."""
    p = PLANTS["acrobot"]()
    problem = Problem(p, p.reward("height"), gamma, np.array([[-1.0], [0.0], [1.0]]))
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    t0 = time.perf_counter()
    basis = Interpolation(Grid(p.x_low, p.x_high, shape))
    for it in fuzzy_q_iteration.run(problem, basis, tol=tol, compiled=compiled):
        if it.delta <= tol:
            break
    seconds = time.perf_counter() - t0
    added = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before
    return basis.n_features, it.k, seconds, added / 1024


def _in_fresh_process(shape, compiled):
    """acrobot_value_iteration in a new process (its memory alone), after numba's start-up there."""
    acrobot_value_iteration((3, 3, 3, 3), compiled=True)
    return acrobot_value_iteration(shape, compiled=compiled)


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
    print("\nacrobot interpolated value iteration, 3 torques, γ = 0.99, height reward, to δ ≤ 0.01 "
          "(each in a fresh process; memory: the peak resident memory the run added)")
    with ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn"), max_tasks_per_child=1) as pool:
        for shape in ((15, 15, 11, 11), (21, 21, 21, 21)):
            for compiled in (True, False):
                points, sweeps, seconds, mib = pool.submit(_in_fresh_process, shape, compiled).result()
                label = "×".join(map(str, shape))
                print(f"  {label:12s} {points:7d} points  {'compiled' if compiled else 'readable (CSR)':15s} "
                      f"{sweeps} sweeps in {seconds:5.1f} s ({1e3 * seconds / sweeps:5.1f} ms/sweep incl. the "
                      f"transition model), +{mib:.0f} MiB")
    print("  target (issue 19): 21×21×21×21 in ≤ 30 s. The limit: 3 × 16 weights a point per sweep stream from "
          "memory (75 MB of weights at 21⁴ over ~10 GB/s here)")

if __name__ == "__main__":
    main()
