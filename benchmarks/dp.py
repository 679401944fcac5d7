"""Dynamic-programming figures of this machine, with ratios against the peers.

    python benchmarks/dp.py [--repeat 5] [--peers]

Rows (the problem of shared/reference/peers.md: DC-motor pendulum, γ = 0.98, Ts = 0.005 s):
- fuzzy Q-iteration to a change ≤ 1e-5 on 41×21×5 and 201×101×5 (wall time with the transition model, sweeps,
  per sweep): the lab's compiled sweeps (lab/compiled/dp.py, several per call, the weights recomputed from the
  grid's fractions) and its readable sweep (Φ' stored as CSR, scipy's mat-vec), which give the same θ bit for bit;
- the straightforward Python baseline measured here: one CSR matrix per action @ V + numpy max;
- LSPI on 7500 uniform transitions, Gaussian RBF 11×11, 3 actions (features, per iteration, iterations);
- the plain dense-numpy LSPI baseline measured here.
With --peers, Drake's FittedValueIteration and MushroomRL's LSPI run in their own virtual
environments (benchmarks/peers/); without it their figures are quoted from peers.md.

The physical limit a sweep is compared with: each (state, action) row reads its cell's 4 values of V at
scattered addresses plus its own 6 numbers (the cell, 4 weights, R) and θ: 11 loads, and this machine's cores
issue at most 3 loads a cycle, so a row costs at least 11/3 cycles (1.5 ns at 2.45 GHz) before any arithmetic.
The figure printed as "floor" is that bound for the sweeps run; LLVM does not vectorize the scattered reads here
(AVX2 gathers issue the same loads), so the kernels run scalar. The second limit is memory traffic: a row moves
64 bytes (b, W, R, θ read, θ' written); "traffic" is those bytes over this machine's copy bandwidth measured on
a working set of the sweep's size (L2 at 41×21, L3 at 201×101).
"""

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import scipy.sparse as sp
from timing import best_of

from lab.algorithms import fuzzy_q_iteration, lspi
from lab.algorithms.problem import Problem
from lab.approximators import RBF, Grid, Interpolation
from lab.systems import Pendulum

QUOTED = {  # peers.md, measured on a machine of this kind
    "drake_41": 0.06, "drake_201": 1.60, "mushroom_features": 7.6, "mushroom_iter": 0.084, "numpy_lspi_total": 1.1,
}
ACTIONS5 = np.array([[-3.0], [-1.0], [0.0], [1.0], [3.0]])


def pendulum_problem(actions):
    p = Pendulum()
    return Problem(p, p.reward("quadratic"), 0.98, actions)


CLOCK_HZ = 2.45e9  # this kind of machine's nominal clock (lscpu's BogoMIPS / 2)
FLOOR_CYCLES_PER_ROW = 11 / 3
TARGETS = {(41, 21): 5e-3, (201, 101): 0.25}  # issue 19


ROW_BYTES = 64


def copy_bandwidth(nbytes: int) -> float:
    """Bytes per second that np.copyto moves (read + write) on a working set of about nbytes."""
    a = np.ones(max(nbytes // 16, 1024))
    b = np.empty_like(a)
    t, _ = best_of(lambda: [np.copyto(b, a) for _ in range(20)], 5)
    return 20 * 2 * a.nbytes / t


def lab_fuzzy(shape, tol=1e-5, compiled=True):
    problem = pendulum_problem(ACTIONS5)
    basis = Interpolation(Grid(problem.system.x_low, problem.system.x_high, shape))
    for it in fuzzy_q_iteration.run(problem, basis, tol=tol, compiled=compiled):
        if it.delta <= tol:
            return it.k


def straightforward_fuzzy(shape, tol=1e-5):
    """What one writes first: one CSR matrix per action, Φ_j @ V each sweep, a dense max."""
    problem = pendulum_problem(ACTIONS5)
    basis = Interpolation(Grid(problem.system.x_low, problem.system.x_high, shape))
    x = basis.centers
    mats, rewards = [], []
    for u in problem.actions:
        us = np.repeat(u[None], len(x), axis=0)
        x_next, r = problem.transition(x, us)
        mats.append(sp.csr_matrix(basis.features(x_next)))
        rewards.append(r)
    theta = np.zeros((len(x), len(mats)))
    k = 0
    while True:
        V = theta.max(axis=1)
        new = np.stack([rewards[j] + 0.98 * (mats[j] @ V) for j in range(len(mats))], axis=1)
        k += 1
        if np.abs(new - theta).max() <= tol:
            return k
        theta = new


def lab_lspi(n=7500, grid=(11, 11), seed=0, max_iter=30, tol=1e-6):
    problem = pendulum_problem(np.array([[-3.0], [0.0], [3.0]]))
    basis = RBF(Grid(problem.system.x_low, problem.system.x_high, grid))
    data = problem.sample_transitions(n, np.random.default_rng(seed))
    t0 = time.perf_counter()
    gen = lspi.run(problem, basis, data)
    first = next(gen)  # includes the feature computation
    t_first = time.perf_counter() - t0
    k, it = 1, first
    t1 = time.perf_counter()
    while it.delta > tol and k < max_iter:
        it = next(gen)
        k += 1
    per_iter = (time.perf_counter() - t1) / max(k - 1, 1)
    return t_first, per_iter, k


def plain_numpy_lspi(n=7500, grid=(11, 11), seed=0, max_iter=30, tol=1e-6):
    """Dense state-action features Φ (N × n m), A = Φᵀ(Φ − γΦ'), as one writes it first."""
    problem = pendulum_problem(np.array([[-3.0], [0.0], [3.0]]))
    basis = RBF(Grid(problem.system.x_low, problem.system.x_high, grid))
    data = problem.sample_transitions(n, np.random.default_rng(seed))
    m, nf = problem.n_actions, basis.n_features
    F, Fn = basis.features(data.x), basis.features(data.x_next)

    def block(feat, a):
        out = np.zeros((len(feat), nf * m))
        for j in range(m):
            out[a == j, j * nf : (j + 1) * nf] = feat[a == j]
        return out

    Phi = block(F, data.u)
    w = np.zeros(nf * m)
    for k in range(1, max_iter + 1):
        h = np.argmax(Fn @ w.reshape(m, nf).T, axis=1)
        A = Phi.T @ (Phi - 0.98 * block(Fn, h))
        w_new = np.linalg.solve(A, Phi.T @ data.r)
        if np.abs(w_new - w).max() <= tol:
            return k
        w = w_new
    return max_iter


def run_peers() -> dict:
    script = Path(__file__).with_name("peers") / "run_peers.sh"
    out = subprocess.run(["bash", str(script)], capture_output=True, text=True)
    if out.returncode != 0:
        print(out.stderr, file=sys.stderr)
        raise SystemExit("peer benchmarks failed (see above)")
    return json.loads(out.stdout.strip().splitlines()[-1])


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--peers", action="store_true", help="run Drake and MushroomRL live in their own venvs")
    args = ap.parse_args()
    peers = dict(QUOTED)
    source = "quoted from peers.md"
    if args.peers:
        peers.update(run_peers())
        source = "measured now"

    print(f"fuzzy Q-iteration, pendulum, 5 actions, γ = 0.98, to ||Δθ||∞ ≤ 1e-5 (best of {args.repeat})")
    lab_fuzzy((5, 5))  # numba's start-up and the kernels' cache load, once per process (lab.compiled.STARTUP_S)
    for shape, drake_key, rep in (((41, 21), "drake_41", args.repeat), ((201, 101), "drake_201", max(1, args.repeat // 2))):
        t, sweeps = best_of(lambda: lab_fuzzy(shape), rep)
        t_readable, _ = best_of(lambda: lab_fuzzy(shape, compiled=False), rep)
        t_plain, sweeps_plain = best_of(lambda: straightforward_fuzzy(shape), rep)
        rows = 5 * shape[0] * shape[1]
        floor = sweeps * rows * FLOOR_CYCLES_PER_ROW / CLOCK_HZ
        traffic = sweeps * rows * ROW_BYTES / copy_bandwidth(rows * ROW_BYTES)
        label = "×".join(map(str, shape))
        print(f"  {label:8s} lab, compiled {t * 1e3:8.1f} ms  {sweeps} sweeps  {t / sweeps * 1e6:6.1f} µs/sweep "
              f"({t / sweeps / rows * 1e9:.1f} ns a row; floor: loads {floor * 1e3:.1f} ms, traffic "
              f"{traffic * 1e3:.1f} ms; target {TARGETS[shape] * 1e3:g} ms)")
        print(f"  {'':8s} lab, readable sweep (CSR)  {t_readable * 1e3:8.1f} ms  ratio {t_readable / t:5.1f}×")
        print(f"  {'':8s} straightforward scipy {t_plain * 1e3:8.1f} ms ({sweeps_plain} sweeps)  ratio {t_plain / t:5.1f}×")
        print(f"  {'':8s} Drake FittedValueIteration {peers[drake_key]:.3f} s ({source})  ratio {peers[drake_key] / t:5.1f}×")

    print(f"LSPI, 7500 uniform transitions, Gaussian RBF 11×11, 3 actions (best of {args.repeat})")
    t_first, per_iter, iters = min((lab_lspi() for _ in range(args.repeat)), key=lambda r: r[0] + r[1])
    total = t_first + per_iter * (iters - 1)
    t_plain, iters_plain = best_of(plain_numpy_lspi, max(1, args.repeat // 2))
    print(f"  lab: features + first iteration {t_first * 1e3:.1f} ms, {per_iter * 1e3:.2f} ms/iteration, "
          f"{iters} iterations, total {total * 1e3:.1f} ms")
    print(f"  plain dense numpy (measured here): {t_plain:.2f} s total, {iters_plain} iterations  ratio {t_plain / total:5.1f}×")
    print(f"  MushroomRL ({source}): features {peers['mushroom_features']:.2f} s, {peers['mushroom_iter'] * 1e3:.0f} ms/iteration  "
          f"ratio per iteration {peers['mushroom_iter'] / per_iter:5.1f}×, features {peers['mushroom_features'] / t_first:5.0f}×")


if __name__ == "__main__":
    main()
