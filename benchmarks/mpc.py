"""Linear MPC's step time on the double integrator (lab/algorithms/mpc.py: one sparse QP built once, OSQP,
warm-started), N = 10, 20, 50, from (−4, 3.5) for 30 steps; against the same QPs solved cold, and, with --peers,
against CasADi's Opti with IPOPT (do-mpc's way and default solver) run in its own venv
(~/.cache/bellman-lab-peers/casadi, made on first use). Then the pendulum's swing-up NMPC (lab/algorithms/nmpc.py:
CasADi multiple shooting, IPOPT, warm-started), N = 10 and 20 periods of 50 ms, from hanging down for 4 s; with
--peers, against do-mpc 5.1.2 on the same problem (its default orthogonal collocation) in that venv.

    python benchmarks/mpc.py [--peers]
"""

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from lab.algorithms import lqr, mpc

A = np.array([[1.0, 1.0], [0.0, 1.0]])
B = np.array([[1.0], [0.5]])
Q, R = np.eye(2), np.eye(1)
U, X = np.array([1.0]), np.array([5.0, 5.0])


def step_times(N: int, warm: bool) -> tuple[np.ndarray, mpc.ClosedLoop]:
    P = lqr.dlqr(A, B, Q, R)[1]
    c = mpc.MPC(A, B, Q, R, N, -U, U, P=P, x_low=-X, x_high=X, warm=warm)
    times, x = [], np.array([-4.0, 3.5])
    xs, us, its = [x], [], []
    for _ in range(30):
        t0 = time.perf_counter()
        sol = c.solve(x)
        times.append(time.perf_counter() - t0)
        x = A @ x + B[:, 0] * sol.u[0]
        xs.append(x)
        us.append(sol.u)
        its.append(sol.iterations)
    return np.array(times), mpc.ClosedLoop(np.array(xs), np.array(us), np.ones(30, bool), np.array(its), [])


VENV = Path.home() / ".cache" / "bellman-lab-peers" / "casadi"
NMPC_HORIZONS = (10, 20)


def peer_venv() -> Path:
    if not (VENV / "bin" / "python").exists():
        subprocess.run([sys.executable, "-m", "venv", str(VENV)], check=True)
        subprocess.run([str(VENV / "bin" / "pip"), "install", "-q", "casadi==3.8.2", "numpy"], check=True)
    if subprocess.run([str(VENV / "bin" / "python"), "-c", "import do_mpc"], capture_output=True).returncode:
        subprocess.run([str(VENV / "bin" / "pip"), "install", "-q", "do-mpc==5.1.2"], check=True)
    return VENV


def peers() -> dict:
    venv = peer_venv()
    P = lqr.dlqr(A, B, Q, R)[1]
    out = subprocess.run([str(venv / "bin" / "python"), str(Path(__file__).with_name("peers") / "casadi_mpc.py"),
                          json.dumps(P.tolist())], capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--peers", action="store_true")
    args = ap.parse_args()
    peer = peers() if args.peers else {}
    for N in (10, 20, 50):
        warm, loop = step_times(N, True)
        cold, cold_loop = step_times(N, False)
        line = (f"MPC N = {N:2d}: {1e3 * np.median(warm):.2f} ms a step (p95 {1e3 * np.percentile(warm, 95):.2f}), "
                f"{loop.iterations.sum()} OSQP iterations in 30 steps; cold {1e3 * np.median(cold):.2f} ms, "
                f"{cold_loop.iterations.sum()} iterations (ratio {np.median(cold) / np.median(warm):.2f}×)")
        if f"casadi_ipopt_{N}" in peer:
            t = peer[f"casadi_ipopt_{N}"]
            same = np.abs(np.array(peer[f"casadi_final_{N}"]) - loop.x[-1]).max()
            line += f"; CasADi + IPOPT {1e3 * t:.2f} ms (ratio {t / np.median(warm):.1f}×, final states within {same:.1e})"
        print(line)
    nmpc_rows(args.peers)


def nmpc_rows(with_peers: bool) -> None:
    from lab.experiments import make_experiment
    from lab.lessons import resolve

    lesson = resolve("pendulum-nmpc-swing-up")
    peer = {}
    if with_peers:
        e = make_experiment(lesson.experiment_config())
        p = e.system
        spec = {"params": {k: getattr(p, k) for k in ("J", "m", "g", "l", "b", "K", "R")},
                "P": e.controller().P.tolist(), "horizons": list(NMPC_HORIZONS)}
        out = subprocess.run([str(peer_venv() / "bin" / "python"),
                              str(Path(__file__).with_name("peers") / "do_mpc_pendulum.py"), json.dumps(spec)],
                             capture_output=True, text=True, check=True)
        peer = json.loads(out.stdout.strip().splitlines()[-1])
    for N in NMPC_HORIZONS:
        e = make_experiment(lesson.experiment_config({"nmpc.horizon": N}))
        its = list(e.receding_horizon())
        ms = np.array([it.diagnostics["solve_ms"] for it in its])
        f = e.figures(its)
        line = (f"NMPC pendulum N = {N}: {np.median(ms):.2f} ms a step (max {ms.max():.1f}, the first solve), up at "
                f"{f['time_up_s']} s, IPOPT iterations median {f['ipopt_iterations_median']:.0f}")
        if str(N) in peer:
            q = peer[str(N)]
            line += (f"; do-mpc {1e3 * q['median_s']:.2f} ms (max {1e3 * q['max_s']:.1f}, ratio "
                     f"{1e3 * q['median_s'] / np.median(ms):.1f}×), up at {q['time_up_s']} s")
        print(line)


if __name__ == "__main__":
    main()
