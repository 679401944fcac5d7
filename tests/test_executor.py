"""Runs in worker processes (lab/compute/executor.py, lab/compute/worker.py): parallel, fair, cancellable, paced, and robust to a
worker that dies. Times are bounds measured in the test's own run, never speed-ups."""

import os
import signal
import threading
import time

import numpy as np
import pytest

from lab.compute.executor import Batch, Failure, Finished, LocalExecutor, RunRequest
from lab.lessons import resolve
from lab.runs.recording import read_recording

pytestmark = pytest.mark.slow


class Watch:
    """Submits one run and keeps what comes back, acknowledging each batch as a page would."""

    def __init__(self, executor, lesson: str, out, overrides: dict | None = None, **request):
        self.events: list = []
        self.first_at: float | None = None
        self.done_at: float | None = None
        self.t0 = time.perf_counter()
        self.started = threading.Event()
        lesson_ = resolve(lesson)
        self.handle = executor.submit(RunRequest(lesson, lesson_.experiment_config(overrides or {}), out, **request),
                                      self._on)

    def _on(self, event) -> None:
        self.events.append(event)
        if isinstance(event, Batch):
            if event.first:
                self.first_at = time.perf_counter() - self.t0
                self.started.set()
            self.handle.ack()
        if isinstance(event, Finished):
            self.done_at = time.perf_counter() - self.t0

    def wait(self, timeout: float = 120.0):
        assert self.handle.wait(timeout), "the run finished"
        return self.finished

    @property
    def finished(self) -> Finished:
        return self.events[-1]

    @property
    def iterations(self) -> int:
        return sum(e.steps for e in self.events if isinstance(e, Batch))

    def iterates(self) -> list:
        return [it for e in self.events if isinstance(e, Batch) for it in e.iterates]


@pytest.fixture(scope="module")
def pool():
    executor = LocalExecutor(workers=2)
    yield executor
    executor.close()
    assert all(w.process.poll() is not None for w in executor.workers), "close() ends every worker process"


LONG = {"algorithm.max_iter": 200_000}  # SARSA's episodes, compiled: about a minute, cancelled long before


def test_two_runs_compute_in_parallel_in_two_workers(pool, tmp_path):
    """Two runs submitted together go to the two worker processes and compute at the same time: each one's first
    iterate comes before the other has finished, in another process, and both give the run's own answer. (How
    much faster two cores make it is a benchmark's question (benchmarks/classroom.py), not a timed assertion.)"""
    Watch(pool, "pendulum-fuzzy-q-iteration", tmp_path / "warm").wait()  # both interpreters warm
    Watch(pool, "pendulum-fuzzy-q-iteration", tmp_path / "warm2").wait()
    alone = Watch(pool, "pendulum-fitted-q-iteration", tmp_path / "alone")
    alone.wait()
    pair = [Watch(pool, "pendulum-fitted-q-iteration", tmp_path / f"pair{i}") for i in range(2)]
    workers = [w.handle.worker for w in pair]
    assert workers[0] is not workers[1], "the second run goes to the idle worker"
    assert workers[0].process.pid != workers[1].process.pid
    for w in pair:
        w.wait()
    a, b = pair
    a_start, b_start = a.t0 + a.first_at, b.t0 + b.first_at
    assert a_start < b.t0 + b.done_at and b_start < a.t0 + a.done_at, "their computing overlapped"
    assert all(w.finished.summary["iterations"] == alone.finished.summary["iterations"] for w in pair)
    assert all(w.finished.summary["history"] == alone.finished.summary["history"] for w in pair)


def test_a_long_run_does_not_hold_back_a_short_one_on_the_same_worker(tmp_path):
    executor = LocalExecutor(workers=1)
    try:
        alone = Watch(executor, "cleaning-robot-q-iteration", tmp_path / "alone")
        alone.wait()
        solo = alone.done_at
        long = Watch(executor, "pendulum-sarsa", tmp_path / "long", LONG)
        assert long.started.wait(60)
        short = Watch(executor, "cleaning-robot-q-iteration", tmp_path / "short")
        short.wait(30)
        # Round-robin with 30 ms slices: the short run's first iterate comes before the long run's next slice, and it
        # finishes after at most a slice of the long run per slice of its own (it needs one or two).
        assert short.first_at < 0.5, short.first_at
        assert short.done_at < solo + 0.5, (short.done_at, solo)
        assert not long.handle.finished.is_set(), "the long run is still going"
        long.handle.cancel()
        long.wait(10)
    finally:
        executor.close()


def test_a_cancelled_run_stops_at_once_and_its_recording_is_complete(pool, tmp_path):
    w = Watch(pool, "pendulum-sarsa", tmp_path / "cancelled", LONG)
    assert w.started.wait(60)
    time.sleep(0.5)
    t0 = time.perf_counter()
    w.handle.cancel()
    finished = w.wait(10)
    stop_s = time.perf_counter() - t0
    assert stop_s < 1.0, f"cancelled in {stop_s:.2f} s (one slice of 30 ms, then the files)"
    s = finished.summary
    assert s["interrupted"] and not s["converged"] and 1 <= s["iterations"] < LONG["algorithm.max_iter"]
    assert s["iterations"] == w.iterations, "the summary holds every iterate the worker sent"
    returns = read_recording(tmp_path / "cancelled" / "run.rrd")["/diagnostics/episode_return"]
    assert sum(b.num_rows for b in returns) == s["iterations"]
    assert sorted(p.name for p in (tmp_path / "cancelled").iterdir()) == ["params.npz", "run.rrd", "summary.json"]


def test_credit_paces_the_worker_and_every_iterate_comes_back_when_asked(pool, tmp_path):
    w = Watch(pool, "pendulum-fuzzy-q-iteration", tmp_path / "paced", credit=0)
    assert w.started.wait(30)
    time.sleep(0.5)
    assert w.iterations == 1, "with no credit, the first iterate only"
    w.handle.grant(3)
    deadline = time.monotonic() + 30  # iterates 2, 3 and 4 each record a snapshot with its greedy rollout
    while w.iterations < 4 and time.monotonic() < deadline:
        time.sleep(0.05)
    time.sleep(0.5)
    assert w.iterations == 4, "three granted, three computed, and no more"
    w.handle.limit(np.inf)
    finished = w.wait(60)
    assert finished.summary["converged"] and finished.summary["iterations"] == w.iterations
    assert len(w.iterates()) < w.iterations, "the last θ of each batch only: what a page can draw"

    every = Watch(pool, "cleaning-robot-q-iteration", tmp_path / "every", every_iterate=True)
    every.wait(30)
    assert [it.k for it in every.iterates()] == list(range(1, every.finished.summary["iterations"] + 1))


def test_a_run_over_its_computing_budget_stops_in_its_worker(pool, tmp_path):
    w = Watch(pool, "pendulum-sarsa", tmp_path / "budget", LONG, max_run_s=0.5)
    finished = w.wait(60)
    failure = next(e for e in w.events if isinstance(e, Failure))
    assert failure.during == "over_time" and 0.5 <= failure.compute_s < 1.5
    assert finished.summary["interrupted"]


def test_a_bad_start_is_refused_with_its_reason(pool, tmp_path):
    blocked = tmp_path / "file"
    blocked.write_text("not a folder")
    w = Watch(pool, "pendulum-fuzzy-q-iteration", blocked / "run")
    w.wait(30)
    failure = next(e for e in w.events if isinstance(e, Failure))
    assert failure.during == "start" and not failure.bug and "file" in failure.reason
    assert w.finished.summary is None


def test_a_worker_that_dies_is_replaced_and_its_run_says_why(tmp_path):
    executor = LocalExecutor(workers=1)
    try:
        w = Watch(executor, "pendulum-sarsa", tmp_path / "killed", LONG)
        assert w.started.wait(60)
        pid = w.handle.worker.process.pid
        os.kill(pid, signal.SIGKILL)
        w.wait(30)
        failure = next(e for e in w.events if isinstance(e, Failure))
        assert failure.bug and "exit code -9" in failure.reason
        after = Watch(executor, "cleaning-robot-q-iteration", tmp_path / "after")
        assert after.wait(60).summary["converged"], "a new worker took its place"
        assert executor.workers[0].process.pid != pid
    finally:
        executor.close()


def test_a_tab_waiting_for_its_worker_says_so(tmp_path):
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).parent))
    from browser import free_port, wait_until
    from student import Student

    from lab.ui.app import LabApp

    # one worker; tests/faults.py makes γ = 0.902's first iterate take 3 s, so that the worker is busy
    app = LabApp(port=free_port(), runs_dir=tmp_path, animate=False, executor=LocalExecutor(1, imports=("faults",)))
    students = []
    try:
        sessions = []
        for _ in range(2):
            before = set(app.sessions)
            students.append(Student(app.url))
            s = wait_until(lambda: next((s for c, s in app.sessions.items() if c not in before), None))
            wait_until(lambda s=s: s.run is not None and s.run.stopped, what="the default run")
            sessions.append(s)
        a, b = sessions
        students[0].send_value(a.controls["gamma"].handles[0], 0.902)
        wait_until(lambda: a.starting is not None, what="A's slow start submitted")
        time.sleep(0.5)
        students[1].send_value(b.controls["gamma"].handles[0], 0.95)
        notice = wait_until(lambda: b.readouts.waiting.content, timeout=10, what="B's page saying it waits")
        assert 'id="waiting-notice"' in notice and "waiting for a worker: 1 other run shares it" in notice
        wait_until(lambda: b.run.config.gamma == 0.95 and b.readouts.waiting.content == "", timeout=30,
                   what="B's run started, the notice gone")
        wait_until(lambda: a.run.config.gamma == 0.902, timeout=30, what="A's slow run started too")
        assert "worker 1 of 1" in b._where(b.run) or b.run.summary is not None
    finally:
        for st in students:
            st.close()
        app.stop()


def test_an_experiments_jobs_run_on_the_workers_in_order_and_lab_runs_own_pool_is_closed(pool):
    """ExecutorJobs, what an experiment's `prepare` is given (lab/experiments/base.py: Jobs): the calls in order
    on the workers, as serial_jobs makes them here; on the page's executor it leaves the workers running; on its
    own (`lab run`) it starts workers at the first call only and stops them on close()."""
    import math

    from lab.compute.executor import ExecutorJobs
    from lab.experiments.base import serial_jobs

    args = [(float(i),) for i in range(5)]
    on_page = ExecutorJobs(pool)
    assert on_page.size == 2 and on_page(math.sqrt, args, 60) == serial_jobs(math.sqrt, args) == [i ** 0.5 for i in
                                                                                                    range(5)]
    on_page.close()
    assert all(w.process.poll() is None for w in pool.workers), "the page's workers are not the jobs' to stop"
    own = ExecutorJobs()
    assert own._executor is None, "no worker before the first job"
    pids = own(os.getpid, [()] * 3, 60)
    started = own._executor
    assert os.getpid() not in pids and set(pids) <= {w.process.pid for w in started.workers}
    own.close()
    assert all(w.process.poll() is not None for w in started.workers)
