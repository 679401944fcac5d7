"""LQR-family figures of this machine: the lessons' learners and iterations, and the batched region of attraction.

    python benchmarks/lqr.py [--repeat 3]

Rows:
- aircraft (5 states, 2 inputs, Q = I, R = I): Riccati value iteration and Hewer policy iteration,
  Bradtke–Barto Q-learning and HDP, each to its lesson's tolerance on delta (wall time,
  iterations, final relative gain error against the DARE); python-control's dlqr for scale;
- the pendulum's region of attraction, 61 × 41 starts × 5 s of saturated LQR, all starts stepped
  at once, against the same rollouts one start at a time (the baseline a loop over states gives).
"""

import argparse
import time

from timing import best_of

from lab.algorithms.evaluation import final_states_inside
from lab.experiments import LQRExperiment
from lab.lessons import resolve


def run_lesson(lesson: str, **overrides):
    exp = LQRExperiment(resolve(lesson).experiment_config(overrides))
    for it in exp.iterates():
        if exp.done(it):
            return it


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    print(f"{'work':58s} {'wall':>10s} {'iterations':>10s} {'gain error':>11s}")
    rows = [("Riccati VI vs PI (both, lockstep) to 1e-9", "aircraft-riccati", {}),
            ("Riccati policy iteration alone", "aircraft-riccati", {"algorithm.name": "riccati_pi"}),
            ("Riccati value iteration alone", "aircraft-riccati", {"algorithm.name": "riccati_vi"}),
            ("Q-learning for LQR (100 samples/iteration, σ = 0.1)", "aircraft-q-learning", {}),
            ("HDP (100 samples/iteration, 50 actor steps)", "aircraft-hdp", {})]
    for label, lesson, overrides in rows:
        t, it = best_of(lambda: run_lesson(lesson, **overrides), args.repeat)
        print(f"{label:58s} {1e3 * t:8.1f} ms {it.k:10d} {it.diagnostics['gain_error']:11.2e}")
    exp = LQRExperiment(resolve("aircraft-riccati").experiment_config())
    import control

    t, _ = best_of(lambda: control.dlqr(*exp.model, exp.Q, exp.R), args.repeat * 10)
    print(f"{'python-control dlqr (one DARE solve)':58s} {1e3 * t:8.2f} ms")

    bal = LQRExperiment(resolve("pendulum-lqr-balance").experiment_config())
    K = next(bal.iterates()).K
    policy = bal.policy(K)
    t_batch, inside = best_of(lambda: bal.region_of_attraction(policy), args.repeat)
    starts = bal.roa_grid.centers
    x0 = starts[:: len(starts) // 40][:40]
    e = bal.config.evaluation
    t0 = time.perf_counter()
    for x in x0:
        final_states_inside(bal.system, policy, x[None], e.duration_s, bal.goal, e.hold_s)
    t_loop = (time.perf_counter() - t0) / len(x0) * len(starts)
    print(f"{'pendulum ROA 61×41 starts × 1000 steps, batched':58s} {1e3 * t_batch:8.1f} ms   "
          f"(fraction caught {inside.mean():.3f})")
    print(f"{'  same, one start at a time (extrapolated from 40)':58s} {1e3 * t_loop:8.1f} ms   "
          f"ratio {t_loop / t_batch:.0f}×")


if __name__ == "__main__":
    main()
