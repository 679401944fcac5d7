"""The acrobot's energy + LQR baseline against the motor it is given: the figures of lesson 18's narrative.

    python benchmarks/swing_up.py

For each torque limit: of 49 starts (hanging at rest, and 48 within ±0.3 rad of it, at rest), the share
that the LQR holds for good after 100 s, the median time it takes over, and, from hanging at rest, the share
of time above the line and on the torque limit. All starts are stepped together; the wall time is per limit.
"""

import time

import numpy as np

from lab.experiments.swing_up import BALANCED_TOL, SwingUpExperiment
from lab.lessons import resolve

TORQUES = (1, 2, 3, 4, 5, 6, 8, 10, 15, 20)


def starts(count: int = 48, seed: int = 1) -> np.ndarray:
    rng = np.random.default_rng(seed)
    near = np.column_stack([rng.uniform(-0.3, 0.3, (count, 2)), np.zeros((count, 2))])
    return np.vstack([np.zeros(4), near])


def outcome(max_torque: float, x0: np.ndarray, duration_s: float = 100.0) -> dict:
    config = resolve("acrobot-reward-design").experiment_config({"algorithm.name": "energy_swing_up",
                                                                  "swing_up.max_torque": max_torque})
    exp = SwingUpExperiment(config)
    pi = exp.controller(next(exp.iterates()))
    p = exp.system
    steps = int(round(duration_s / p.dt))
    x, caught_from = x0.copy(), np.zeros(len(x0))
    above = on_limit = 0
    t0 = time.perf_counter()
    for k in range(steps):
        caught_from[~pi.catching(x)] = (k + 1) * p.dt
        u = pi(x)
        on_limit += abs(u[0, 0]) >= max_torque - 1e-9
        x = p.step(x, u)
        above += p.tip_height(x[:1])[0] > 1
    seconds = time.perf_counter() - t0
    balanced = np.abs(pi.deviation(x)).max(axis=1) <= BALANCED_TOL
    return {"balanced": balanced.mean(), "median_caught_s": np.median(caught_from[balanced]) if balanced.any() else None,
            "from_rest_caught_s": caught_from[0] if balanced[0] else None, "from_rest_above": above / steps,
            "from_rest_on_limit": on_limit / steps, "seconds": seconds}


def main() -> None:
    x0 = starts()
    print(f"energy + LQR on the acrobot (5 Hz, 100 s), {len(x0)} starts per torque limit")
    print(f"{'|τ| ≤ N m':>10} {'caught':>7} {'median':>8} {'from rest':>10} {'above':>6} {'on limit':>9} {'wall':>7}")
    for tau in TORQUES:
        o = outcome(tau, x0)
        median = "–" if o["median_caught_s"] is None else f"{o['median_caught_s']:.1f} s"
        rest = "never" if o["from_rest_caught_s"] is None else f"{o['from_rest_caught_s']:.1f} s"
        print(f"{tau:>10g} {100 * o['balanced']:>6.0f}% {median:>8} {rest:>10} {100 * o['from_rest_above']:>5.0f}% "
              f"{100 * o['from_rest_on_limit']:>8.0f}% {o['seconds']:>6.2f}s")


if __name__ == "__main__":
    main()
