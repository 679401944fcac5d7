"""Grading a class: `lab grade` on generated submissions of the fuzzy-QI assignment, on this machine's cores.

    python benchmarks/grading.py [--settings 200] [--code 50] [--jobs 2]

Prints:
- settings tasks: N generated settings.toml (grids, action sets, γ around the reference's), graded through the
  executor's pre-started worker processes: total wall time and per submission;
- code tasks: M generated bellman_backup.py (right, wrong, slow, broken), each in its sandbox: total, and the
  sandbox's own overhead (start to ready, one call, close);
- the baseline: one fresh interpreter per run (`python -m lab run`), measured on a few and scaled to N runs on
  the same cores, and its ratio to the pool.
Target (issue 15): 200 settings submissions in under 60 s.
"""

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from lab.grading.assignment import resolve_assignment
from lab.grading.grade import Grader
from lab.grading.sandbox import Sandbox, isolation

BACKUPS = {
    "right": "def bellman_backup(theta, phi_next, R, gamma):\n    n, m = R.shape\n"
             "    return R + gamma * (phi_next @ theta.max(axis=1)).reshape(m, n).T\n",
    "min": "def bellman_backup(theta, phi_next, R, gamma):\n    n, m = R.shape\n"
           "    return R + gamma * (phi_next @ theta.min(axis=1)).reshape(m, n).T\n",
    "syntax": "def bellman_backup(theta, phi_next, R, gamma)\n    return R\n",
    "loop": "import numpy as np\ndef bellman_backup(theta, phi_next, R, gamma):\n    n, m = R.shape\n"
            "    v = np.array([theta[i].max() for i in range(n)])\n"
            "    return R + gamma * (phi_next @ v).reshape(m, n).T\n",
}


def settings_class(folder: Path, n: int, seed: int = 0) -> None:
    rng = np.random.default_rng(seed)
    for i in range(n):
        grid = [int(rng.choice([11, 15, 19, 23, 27])), int(rng.choice([7, 11, 13]))]
        actions = [[-3, 0, 3], [-3, -1, 0, 1, 3], [-2, 0, 2]][rng.integers(3)]
        gamma = float(rng.choice([0.975, 0.978, 0.98, 0.99]))
        d = folder / f"s{i:03d}"
        d.mkdir(parents=True)
        (d / "settings.toml").write_text(f'[small-basis]\n"approximator.grid" = {grid}\nactions = {actions}\n'
                                         f'[smallest-gamma]\ngamma = {gamma}\n')


def code_class(folder: Path, n: int) -> None:
    kinds = list(BACKUPS)
    for i in range(n):
        d = folder / f"c{i:03d}"
        d.mkdir(parents=True)
        (d / "bellman_backup.py").write_text(BACKUPS[kinds[i % len(kinds)]])


def only(assignment, kind: str, folder: Path) -> Path:
    """The assignment with its tasks of one kind, as a file of its own."""
    text = assignment.path.read_text()
    blocks = text.split("[[tasks]]")
    kept = [b for b in blocks[1:] if f'kind = "{kind}"' in b]
    path = folder / assignment.path.name
    path.write_text(blocks[0] + "".join("[[tasks]]" + b for b in kept))
    return path


def sandbox_overhead(folder: Path, repeats: int = 10) -> tuple[float, float, float]:
    folder.mkdir(parents=True, exist_ok=True)
    source = BACKUPS["right"].encode()
    start, call, close = [], [], []
    import scipy.sparse as sp
    args = (np.zeros((20, 3)), sp.eye(60, 20, format="csr"), np.ones((20, 3)), 0.9)
    for i in range(repeats):
        t0 = time.perf_counter()
        box = Sandbox(folder / f"box{i}", "bellman_backup.py", source, "bellman_backup", ("theta", "phi_next", "R", "gamma")).__enter__()
        t1 = time.perf_counter()
        box.call(*args)
        t2 = time.perf_counter()
        box.close()
        t3 = time.perf_counter()
        start.append(t1 - t0)
        call.append(t2 - t1)
        close.append(t3 - t2)
    return float(np.median(start)), float(np.median(call)), float(np.median(close))


def fresh_interpreter_run_s(folder: Path, repeats: int = 3) -> float:
    times = []
    for i in range(repeats):
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "lab", "run", "pendulum-fuzzy-q-iteration", "--quiet", "--out",
                        str(folder / f"fresh{i}"), "--set", "approximator.grid=[19,11]", "--set",
                        "actions=[-3,0,3]"], check=True, capture_output=True)
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--settings", type=int, default=200)
    ap.add_argument("--code", type=int, default=50)
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    args = ap.parse_args()
    a = resolve_assignment("fuzzy-q-iteration")
    work = Path(tempfile.mkdtemp(prefix="lab-grading-bench-"))
    try:
        print(f"machine: {os.cpu_count()} cores, --jobs {args.jobs}, sandbox: {isolation()}")
        settings_class(work / "settings-class", args.settings)
        t0 = time.perf_counter()
        Grader(resolve_assignment(str(only(a, "settings", work))), work / "settings-class", work / "settings-out",
               args.jobs, show_progress=False).grade()
        settings_s = time.perf_counter() - t0
        print(f"settings: {args.settings} submissions (3 runs each: two tasks and the smallest-γ probe) in "
              f"{settings_s:.1f} s, {settings_s / args.settings * 1000:.0f} ms per submission (target: 200 in 60 s)")
        timings = [json.loads(f.read_text())["timing"] for f in (work / "settings-out").glob("s*/*/*/summary.json")]
        parts = {k: 1000 * float(np.mean([t[k] for t in timings])) for k in timings[0]}
        print(f"          a run's time in its worker, mean of {len(timings)}: "
              + ", ".join(f"{k.removesuffix('_s')} {v:.0f} ms" for k, v in parts.items())
              + f"; total {sum(parts.values()):.0f} ms")

        code_class(work / "code-class", args.code)
        t0 = time.perf_counter()
        Grader(resolve_assignment(str(only(a, "code", work))), work / "code-class", work / "code-out", args.jobs,
               show_progress=False).grade()
        code_s = time.perf_counter() - t0
        print(f"code:     {args.code} submissions in {code_s:.1f} s, {code_s / args.code * 1000:.0f} ms per submission")
        start, call, close = sandbox_overhead(work / "overhead")
        print(f"sandbox:  start to ready {start * 1000:.0f} ms, one small call {call * 1000:.2f} ms, "
              f"close {close * 1000:.0f} ms (medians of 10)")

        fresh = fresh_interpreter_run_s(work)
        scaled = fresh * 3 * args.settings / args.jobs  # three runs per submission (two tasks, one probe)
        print(f"baseline: a fresh interpreter per run takes {fresh:.2f} s (imports included); "
              f"{3 * args.settings} runs on {args.jobs} cores ≈ {scaled:.0f} s; pool / fresh = "
              f"{settings_s / scaled:.2f}")
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
