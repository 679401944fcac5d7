"""A headless run's wall time against its algorithm's: `lab run` of each lesson, in this process, best of 3.

    python benchmarks/headless.py [LESSON ...]

First the first lesson as a lone `lab run` in a fresh interpreter (numba not started: `lab.compiled.pays`), then
numba is started as a worker starts it (`lab.compute.worker.warm_up_compiled`) and every lesson runs in this process. Prints per
lesson: iterations, wall_time_s and its breakdown (summary.json's `timing`: start, algorithm,
evaluation (the greedy rollouts, and a region of attraction where the lesson draws one), recording, writing),
the time beyond the algorithm; then the run's snapshot iterates rolled out as a run does (together, compiled
where the plant and basis allow) against the readable rollout one snapshot at a time (the baseline: what a run
did before), with the ratio.
Target (issue 19): a default fuzzy-QI run within about 2× its algorithm's time plus tens of ms.
"""

import argparse
import json
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from timing import best_of

from lab.compute.worker import warm_up_compiled
from lab.experiments import make_experiment
from lab.lessons import resolve
from lab.runs.runner import _snapshot_iterates, run_lesson

DEFAULT = ("pendulum-fuzzy-q-iteration", "pendulum-fitted-q-iteration", "pendulum-lspi", "acrobot-reward-design",
           "pendulum-lqr-balance", "aircraft-riccati")


def snapshot_rollouts_s(lesson_id: str) -> tuple[float, float]:
    """(together, one at a time): the rollouts of the run's snapshot iterates, in one batch and one by one."""
    config = resolve(lesson_id).experiment_config({})
    exp = make_experiment(config)
    snapshots = []
    for it in exp.iterates():
        if it.k in _snapshot_iterates() or exp.done(it):
            snapshots.append(it)
        if exp.done(it):
            break
    together, _ = best_of(lambda: exp.evaluate_iterates(snapshots), 3)
    exp.compiled_rollouts = False  # the baseline: the readable rollout, one per snapshot (what a run did before)
    t0 = time.perf_counter()
    for it in snapshots:
        exp.evaluate_iterate(it)
    return together, time.perf_counter() - t0


def cold_lab_run(lesson_id: str, work: Path) -> tuple[float, float]:
    """(process seconds, its summary's wall_time_s): `lab run` in a fresh interpreter, as a user types it."""
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "lab", "run", lesson_id, "--out", str(work / f"cold-{lesson_id}"),
                    "--quiet"], check=True)
    process_s = time.perf_counter() - t0
    return process_s, json.loads((work / f"cold-{lesson_id}" / "summary.json").read_text())["wall_time_s"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("lessons", nargs="*", default=DEFAULT)
    args = ap.parse_args()
    work = Path(tempfile.mkdtemp(prefix="lab-headless-bench-"))
    try:
        for lesson_id in args.lessons[:1]:
            process_s, wall = cold_lab_run(lesson_id, work)
            print(f"a lone `lab run {lesson_id}` in a fresh interpreter: {process_s:.2f} s in all, wall_time_s "
                  f"{wall * 1000:.0f} ms (numba not started: the readable paths, lab.compiled.pays)")
        warm_up_compiled()
        print("in a process with numba started (a worker of the page, a sweep or the grading), best of 3:")
        print(f"{'lesson':30s} {'iters':>6s} {'wall':>8s} {'start':>7s} {'alg':>8s} {'evaluate':>9s} {'record':>7s} "
              f"{'write':>6s} {'beyond alg':>10s} | snapshot rollouts: as a run does, readable one at a time (ratio)")
        for lesson_id in args.lessons:
            config = resolve(lesson_id).experiment_config({})
            run_lesson(lesson_id, config, work / "warm", show_progress=False)  # imports, caches
            _, run = best_of(lambda: run_lesson(lesson_id, config, work / lesson_id, show_progress=False), 3)
            s = run.summary
            t = s["timing"]
            together, alone = snapshot_rollouts_s(lesson_id) if run.exp.is_control else (float("nan"),) * 2
            ms = {k: 1000 * v for k, v in t.items()}
            print(f"{lesson_id:30s} {s['iterations']:6d} {1000 * s['wall_time_s']:6.0f}ms {ms['starting_s']:5.0f}ms "
                  f"{ms['algorithm_s']:6.0f}ms {ms['evaluation_s']:7.0f}ms {ms['recording_s']:5.0f}ms "
                  f"{ms['writing_s']:4.0f}ms {1000 * s['wall_time_s'] - ms['algorithm_s']:8.0f}ms | "
                  f"{1000 * together:5.0f} ms, {1000 * alone:6.0f} ms ({alone / together:.1f}×)")
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
