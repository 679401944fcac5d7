"""Runs on a real Dask cluster (lab/compute/cluster.py): a scheduler and two workers, each its own process, as
`dask scheduler` and `dask worker` start them. A run computes the same answer there as here, is paced, cancelled
and ends with a Failure when its worker dies; a page's runs compute on it; `lab sweep --executor` uses it."""

import csv
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("distributed")

from browser import free_port, wait_until  # noqa: E402
from student import Student  # noqa: E402
from test_executor import LONG, Watch  # noqa: E402

from lab.compute.cluster import DaskExecutor  # noqa: E402
from lab.compute.executor import ExecutorUnavailable, Failure  # noqa: E402
from lab.lessons import resolve  # noqa: E402
from lab.runs.runner import run_lesson  # noqa: E402

pytestmark = pytest.mark.slow

TESTS = Path(__file__).parent


def _start(args: list[str], log: Path) -> subprocess.Popen:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(TESTS), *(p for p in sys.path if p)])}
    return subprocess.Popen([sys.executable, "-m", *args], stdout=open(log, "w"), stderr=subprocess.STDOUT,
                            env=env, cwd=log.parent)


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    """(address, the worker processes): one scheduler and two single-threaded workers on this machine."""
    from distributed import Client

    logs = tmp_path_factory.mktemp("cluster")
    address = f"tcp://127.0.0.1:{free_port()}"
    port = address.rsplit(":", 1)[1]
    procs = [_start(["distributed.cli.dask_scheduler", "--host", "127.0.0.1", "--port", port, "--no-dashboard"],
                    logs / "scheduler.log")]
    workers = [_start(["distributed.cli.dask_worker", address, "--host", "127.0.0.1", "--nthreads", "1",
                       "--no-nanny", "--no-dashboard",
                       "--name", f"w{i}", "--local-directory", str(logs / f"w{i}")], logs / f"w{i}.log")
               for i in range(2)]
    procs += workers
    try:
        with Client(address, timeout=30, set_as_default=False) as client:
            client.wait_for_workers(2, timeout=60)
        yield address, workers
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in procs:
            try:
                p.wait(20)
            except subprocess.TimeoutExpired:
                p.kill()


@pytest.fixture(scope="module")
def executor(cluster):
    ex = DaskExecutor(cluster[0], imports=("faults",))
    yield ex
    ex.close()
    assert ex.runs == 0


def test_a_run_on_the_cluster_computes_what_it_computes_here(executor, tmp_path):
    lesson = resolve("pendulum-fuzzy-q-iteration")
    here = run_lesson(lesson.id, lesson.experiment_config({}), tmp_path / "here", show_progress=False)
    there = Watch(executor, lesson.id, tmp_path / "there").wait(120).summary
    assert there["converged"] and there["iterations"] == here.summary["iterations"]
    ours, theirs = np.load(tmp_path / "here" / "params.npz"), np.load(tmp_path / "there" / "params.npz")
    np.testing.assert_array_equal(ours["theta"], theirs["theta"])
    assert there["evaluation"]["return"] == pytest.approx(here.summary["evaluation"]["return"], rel=1e-12)


def test_two_runs_go_to_the_two_workers_and_are_paced_and_cancelled(executor, tmp_path):
    paced = Watch(executor, "pendulum-fuzzy-q-iteration", tmp_path / "paced", credit=0)
    long = Watch(executor, "pendulum-sarsa", tmp_path / "long", LONG)
    assert paced.handle.worker is not long.handle.worker, "the second run goes to the worker with no run"
    assert paced.started.wait(60) and long.started.wait(60)
    time.sleep(0.5)
    assert paced.iterations == 1, "with no credit, the first iterate only"
    paced.handle.grant(3)
    wait_until(lambda: paced.iterations >= 4, timeout=30, what="three granted iterates")
    time.sleep(0.5)
    assert paced.iterations == 4, "three granted, three computed, and no more"

    t0 = time.perf_counter()
    long.handle.cancel()
    s = long.wait(10).summary
    print(f"cancelled in {time.perf_counter() - t0:.2f} s")
    assert time.perf_counter() - t0 < 2.0
    assert s["interrupted"] and s["iterations"] == long.iterations
    paced.handle.cancel()
    assert paced.wait(10).summary["iterations"] == 4


def test_a_run_over_its_budget_stops_on_its_cluster_worker(executor, tmp_path):
    w = Watch(executor, "pendulum-sarsa", tmp_path / "budget", LONG, max_run_s=0.5)
    w.wait(60)
    failure = next(e for e in w.events if isinstance(e, Failure))
    assert failure.during == "over_time" and 0.5 <= failure.compute_s < 1.5
    assert w.finished.summary["interrupted"]


def test_a_session_computes_on_the_cluster(cluster, tmp_path):
    from lab.ui.app import LabApp

    app = LabApp(port=free_port(), runs_dir=tmp_path, animate=False, executor=DaskExecutor(cluster[0]))
    student = None
    try:
        student = Student(app.url)
        s = wait_until(lambda: next(iter(app.sessions.values()), None), what="the tab's session")
        wait_until(lambda: s.run is not None and s.run.stopped, what="the default run")
        student.send_value(s.controls["gamma"].handles[0], 0.95)
        wait_until(lambda: s.run.config.gamma == 0.95 and s.run.summary is not None, timeout=120,
                   what="the new run computed on the cluster")
        assert s.run.summary["converged"]
        assert (Path(s.run.summary["recording"])).is_file()
    finally:
        if student is not None:
            student.close()
        app.stop()


def test_lab_sweep_on_the_cluster(cluster, tmp_path):
    out = tmp_path / "sweep"
    done = subprocess.run([sys.executable, "-m", "lab", "sweep", "cleaning-robot-q-iteration", "--set",
                           "gamma=0.5,0.9", "--executor", cluster[0], "--out", str(out), "--quiet"],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    rows = list(csv.DictReader(open(out / "sweep.csv")))
    assert [r["gamma"] for r in rows] == ["0.5", "0.9"] and all(r["converged"] == "True" for r in rows)


def test_grading_on_the_cluster_gives_the_local_pool_s_grades(cluster, tmp_path, monkeypatch):
    """Settings runs and sandboxed code tasks both compute on the cluster: with sandboxes made impossible in this
    process, the cluster's grades (a crash and a socket caught by the sandbox among them) are the local pool's."""
    import shutil

    from test_grading import BAD

    import lab.grading.grade as grading
    from lab.grading.assignment import resolve_assignment

    a = resolve_assignment("fuzzy-q-iteration")
    shutil.copytree(a.reference, tmp_path / "class" / "ref")
    (tmp_path / "class" / "low").mkdir()
    (tmp_path / "class" / "low" / "settings.toml").write_text(
        '[small-basis]\n"approximator.grid" = [11, 7]\nactions = [-3, 0, 3]\n[smallest-gamma]\ngamma = 0.99\n')
    for bad in ("crash", "socket"):
        shutil.copytree(a.reference, tmp_path / "class" / bad)
        (tmp_path / "class" / bad / "bellman_backup.py").write_text(BAD[bad][0])
    here = grading.grade(a, tmp_path / "class", tmp_path / "here", jobs=2, show_progress=False)

    class NoSandboxHere:
        def __init__(self, *args, **kwargs):
            raise RuntimeError("a code task ran in the grading process, not on the cluster")

    monkeypatch.setattr(grading, "Sandbox", NoSandboxHere)
    there = grading.grade(a, tmp_path / "class", tmp_path / "there", jobs=2, executor=cluster[0], show_progress=False)
    assert [(r.student, r.task, r.points, r.reason) for r in there] == \
        [(r.student, r.task, r.points, r.reason) for r in here]
    assert sum(r.points for r in here if r.student == "ref") == a.points
    assert [r.points for r in here if r.student == "low"] == [2.0, 2.0, 0.0]
    backup = {r.student: r for r in there if r.task == "backup"}
    assert backup["crash"].points == 0 and "crashed" in backup["crash"].reason
    assert backup["socket"].points == 0 and "no network" in backup["socket"].reason, backup["socket"].reason
    assert (tmp_path / "there" / "ref" / "backup" / "run" / "run.rrd").is_file()


def test_no_cluster_at_the_address_is_a_clear_error():
    with pytest.raises(ExecutorUnavailable, match="no Dask scheduler answers at tcp://127.0.0.1:"):
        DaskExecutor(f"tcp://127.0.0.1:{free_port()}", timeout=1)


def test_a_cluster_worker_that_dies_ends_its_run_with_the_reason(cluster, tmp_path):
    """Last: it takes a worker away from the module's cluster."""
    doomed = DaskExecutor(cluster[0])
    try:
        victim = Watch(doomed, "pendulum-sarsa", tmp_path / "killed", LONG)
        assert victim.started.wait(60)
        address = victim.handle.worker.address
        pid = doomed.client.run(os.getpid, workers=[address])[address]
        assert pid in [p.pid for p in cluster[1]]
        os.kill(pid, 9)
        victim.wait(60)
        failure = next(e for e in victim.events if isinstance(e, Failure))
        assert failure.bug and "the cluster worker computing this run failed" in failure.reason, failure.reason
        assert doomed.runs == 0
    finally:
        doomed.close()
