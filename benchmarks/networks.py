"""The wheeled-pendulum study's and DQN's figures on this machine.

    python benchmarks/networks.py [--trajectories 100] [--seeds 5] [--skip-nfq]

Rows:
- optSF: the optimal trajectories (solve_bvp on Pontryagin's conditions, t_f = 3 s) serially and as jobs on a
  LocalExecutor of one worker per core (what the page does), with the ratio; then the MLP's fit.
- NFQ: the lesson's 200 episodes (seed 0): wall time, transitions refitted, time per episode at the end.
- DQN: the cart-pole lesson to a balancing network (the lesson's "solved" rule) for each seed: episodes, steps,
  seconds, and steps per second.
No peer is run: a DQN peer (Stable-Baselines3, CleanRL or MushroomRL on Gymnasium's CartPole) needs torch, whose
PyPI wheels bring gigabytes of CUDA libraries this project has no use for.
"""

import argparse
import os
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # small matrices: one BLAS thread per process is fastest

import numpy as np  # noqa: E402

from lab.algorithms import nfq, optsf  # noqa: E402
from lab.compute.executor import ExecutorJobs, LocalExecutor  # noqa: E402
from lab.experiments import make_experiment  # noqa: E402
from lab.experiments.wheeled import optimal_trajectories_on  # noqa: E402
from lab.lessons import resolve  # noqa: E402
from lab.spec.config import make_config  # noqa: E402


def experiment(lesson_id: str, **overrides):
    return make_experiment(make_config(resolve(lesson_id).config, overrides))


def bench_optsf(trajectories: int) -> None:
    exp = experiment("wheeled-pendulum-lqr-optsf-nfq", **{"comparison.trajectories": trajectories})
    problem = exp.optimal_problem(exp.config.comparison.trajectory_s)
    K, P = exp.lqr_solution
    t0 = time.perf_counter()
    data = optsf.optimal_dataset(problem, exp.optsf_starts, K, P)
    serial = time.perf_counter() - t0
    ex = LocalExecutor()
    try:
        optimal_trajectories_on(ExecutorJobs(ex))(problem, exp.optsf_starts[:2], K, P)  # the workers started and warm
        t0 = time.perf_counter()
        parallel_data = optimal_trajectories_on(ExecutorJobs(ex))(problem, exp.optsf_starts, K, P)
        parallel = time.perf_counter() - t0
    finally:
        ex.close()
    assert np.array_equal(parallel_data.u, data.u)
    t0 = time.perf_counter()
    model, mse = optsf.fit_state_feedback(data, exp.system.x_low, exp.system.x_high)
    fit_s = time.perf_counter() - t0
    print(f"optSF: {trajectories} BVPs ({data.solved} solved, {data.failed} failed): serial {serial:.1f} s "
          f"({1e3 * serial / trajectories:.0f} ms each), executor of {ex.size} workers {parallel:.1f} s, "
          f"ratio {serial / parallel:.2f}×; the same trajectories")
    print(f"optSF: MLP of {model.w.size} weights on {len(data.u):,} samples to held-out MSE {mse:.2g} in {fit_s:.1f} s")


def bench_nfq() -> None:
    exp = experiment("wheeled-pendulum-lqr-optsf-nfq")
    t0 = time.perf_counter()
    last, marks = None, []
    for it in nfq.run(exp.system, exp.task, exp.settings, np.random.default_rng(exp.config.seed)):
        marks.append(time.perf_counter())
        last = it
    total = time.perf_counter() - t0
    per_last = (marks[-1] - marks[-11]) / 10
    print(f"NFQ: {last.k} episodes in {total:.1f} s ({last.diagnostics['transitions']:,} transitions at the end, "
          f"{per_last:.2f} s an episode there); the selected network is episode {last.diagnostics['selected']}'s")


def bench_dqn(seeds: int) -> None:
    for seed in range(seeds):
        exp = experiment("cartpole-dqn", seed=seed)
        t0 = time.perf_counter()
        for it in exp.iterates():
            if exp.done(it):
                break
        seconds = time.perf_counter() - t0
        steps = it.diagnostics["steps"]
        solved = bool((exp.balanced_steps(it.theta) >= exp.settings.max_steps).all())
        print(f"DQN seed {seed}: {'solved' if solved else 'not solved'} after {it.k} episodes, {steps:,} steps, "
              f"{seconds:.1f} s ({steps / seconds:,.0f} steps/s, learning included)")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--trajectories", type=int, default=100)
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--skip-nfq", action="store_true")
    args = ap.parse_args()
    bench_optsf(args.trajectories)
    if not args.skip_nfq:
        bench_nfq()
    bench_dqn(args.seeds)


if __name__ == "__main__":
    main()
