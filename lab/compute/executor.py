"""Where runs compute: one small interface (submit a run, stream its iterates back, cancel it) and its local pool.

The page, `lab sweep` and grading hand a `RunRequest` to an executor and get a `RunHandle`. The worker computing it
(lab/compute/worker.py) sends `Batch`es of iterates as it goes, then exactly one `Finished`; a `Failure` says why a run
could not start or stopped early. Callbacks run on the executor's reader threads: they should only post the event
to the consumer's own thread.

Flow control keeps a fast algorithm from outrunning the page: a run computes only while it has credit (iterates
the consumer asked for: `limit`, `grant`), and at most `WINDOW` batches of it wait unacknowledged (`ack`), unless
the request says the consumer only collects them (`acks=False`: a sweep, grading).

`LocalExecutor` runs a fixed pool of worker processes on this machine (default: one per core). Each worker holds
many runs and shares itself fairly between them (lab/compute/worker.py says how); a new run goes to the worker with the
fewest runs. `DaskExecutor` (lab/compute/cluster.py) runs them on a Dask cluster instead; `lab.compute.cluster.open_executor` picks.
"""

import functools
import itertools
import math
import os
import socket
import subprocess
import sys
import threading
import traceback
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from multiprocessing.connection import Connection
from pathlib import Path
from typing import Any, Protocol

from lab.algorithms.evaluation import Rollout
from lab.algorithms.iterate import Iterate
from lab.spec.config import ExperimentConfig


class ExecutorUnavailable(RuntimeError):
    """The executor asked for cannot be had (no cluster at the address, its extra not installed)."""


WINDOW = 2  # batches of one run in flight before its worker waits for the consumer's ack


@dataclass(frozen=True)
class RunRequest:
    """One run to compute: what `runner.Run` takes, the compute budget and how the iterates come back."""

    lesson_id: str
    config: ExperimentConfig
    out_dir: Path
    max_run_s: float = math.inf  # seconds of computing; over it the run stops (its recording closed)
    every_iterate: bool = False  # send every iterate's θ (else the last of each batch: what a page can draw)
    credit: float = math.inf  # iterates it may compute before the consumer asks for more
    acks: bool = True  # the consumer acknowledges each batch (a page that draws); False: it only collects them
    extras: tuple[str, ...] = ()  # names in lab.experiments.EXTRAS, evaluated once in the worker, sent with the first batch
    source: tuple = ()  # the lesson's published numbers (lab/spec/sources.py), compared in summary.json's `source`


@dataclass
class Batch:
    """The iterates a worker computed in one slice (θ decimated unless every_iterate) and the run's state after."""

    run_id: int
    first: bool  # the run's first iterate is in it: the run has started
    steps: int  # iterates computed in the slice (len(history))
    iterates: list[Iterate]
    history: list[dict]  # the summary's history entries of those iterates, all of them
    rollout: Rollout | None  # the greedy rollout at the latest snapshot, when it is new
    stopped: bool
    converged: bool
    compute_s: float  # the run's computing so far
    extras: dict | None = None  # the request's extras, with the first batch
    snapshots: list[Iterate] = field(default_factory=list)  # the slice's snapshot iterates kept for recall


@dataclass
class Failure:
    """The run could not start (`during="start"`), the algorithm stopped it ("run") or it ran out of time
    ("over_time")."""

    run_id: int
    during: str
    reason: str
    remedy: str | None = None  # the config key that avoids it (AlgorithmError), when the registry knows one
    bug: bool = False  # not the learner's doing: the worker's log has the traceback
    compute_s: float = 0.0


@dataclass
class Finished:
    """The last event of every run: its summary (None if it never started), or why its files could not be written."""

    run_id: int
    summary: dict | None = None
    error: str | None = None


@dataclass
class JobDone:
    """The one event of a job (`Executor.call`): what the function returned, or why it did not return."""

    run_id: int
    result: Any = None
    error: str | None = None


Event = Batch | Failure | Finished | JobDone


class Place(Protocol):
    """Where a run computes, as its handle sees it: a worker process, or a cluster worker (lab/compute/cluster.py)."""

    index: int

    @property
    def handles(self) -> Mapping[int, object]:
        """What it computes: runs (and jobs), by id."""
        ...

    def send(self, message: tuple) -> None:
        """A message to the process that computes them (dropped once it has gone)."""
        ...


class RunHandle:
    """The consumer's end of one submitted run."""

    def __init__(self, worker: Place, run_id: int, request: RunRequest, on_event: Callable[[Event], None]):
        self.worker, self.id, self.request, self.on_event = worker, run_id, request, on_event
        self.finished = threading.Event()
        self.started = False
        self._limit: float | None = request.credit

    def limit(self, n: float) -> None:
        """Set the iterates it may still compute (0 pauses, inf runs freely)."""
        if n != self._limit:
            self._limit = n
            self.worker.send(("limit", self.id, n))

    def grant(self, n: int) -> None:
        """Allow n more iterates (a paced speed, a step)."""
        self._limit = None
        self.worker.send(("grant", self.id, n))

    def ack(self) -> None:
        """One batch consumed: the worker may compute another."""
        self.worker.send(("ack", self.id))

    def cancel(self) -> None:
        """Stop at once: the worker finishes the run as interrupted (its files hold every iterate so far)."""
        if not self.finished.is_set():
            self.worker.send(("cancel", self.id))

    def wait(self, timeout: float | None = None) -> bool:
        """Wait for the run's Finished event; False if `timeout` seconds passed first."""
        return self.finished.wait(timeout)

    def _lost(self, reason: str) -> None:
        """Its worker is gone: the run says why, and ends."""
        for event in (Failure(self.id, "run" if self.started else "start", reason, bug=True), Finished(self.id)):
            self._deliver(event)

    @property
    def ahead(self) -> int:
        """Other runs sharing its worker."""
        return max(0, len(self.worker.handles) - 1)

    def _deliver(self, event: Event) -> None:
        if isinstance(event, Batch) and event.first:
            self.started = True
        try:
            self.on_event(event)
        finally:
            if isinstance(event, Finished):
                self.finished.set()


class JobHandle:
    """A job: one function called in a worker (a code task's sandboxed grading), not a run of iterates."""

    def __init__(self, run_id: int, on_done: Callable[[JobDone], None]):
        self.id, self.on_done = run_id, on_done
        self.finished = threading.Event()

    def _deliver(self, event: JobDone) -> None:
        try:
            self.on_done(event)
        finally:
            self.finished.set()

    def _lost(self, reason: str) -> None:
        self._deliver(JobDone(self.id, error=reason))


class Executor(Protocol):
    """Where runs and jobs compute: the local pool of worker processes (LocalExecutor) or a Dask cluster
    (lab/compute/cluster.py)."""
    size: int  # runs it computes at once

    def submit(self, request: RunRequest, on_event: Callable[[Event], None]) -> RunHandle:
        """Start the run on a worker; on_event gets its batches of iterates, a Failure if it fails, and Finished."""
        ...

    def call(self, fn: Callable, args: tuple, on_done: Callable[[JobDone], None]) -> JobHandle:
        """Call fn(*args) in a worker (fn importable by name, args and result picklable); on_done gets its
        JobDone. A worker takes its jobs in turn with the slices of its runs, one job at a time."""
        ...

    def close(self, timeout: float = 30.0) -> None:
        """End every run (its files written) and stop the workers within `timeout` seconds."""
        ...


def map_jobs(executor: "Executor", fn: Callable, arg_tuples: list[tuple], timeout: float | None = None) -> list:
    """[fn(*args) for args in arg_tuples], each call a job on the executor's workers (so in parallel), in order;
    the first job's error is raised (as RuntimeError) once all have come back."""
    done = threading.Event()
    results: list = [None] * len(arg_tuples)
    errors: list = [None] * len(arg_tuples)
    left = [len(arg_tuples)]
    lock = threading.Lock()

    def on_done(i: int, event: "JobDone") -> None:
        results[i], errors[i] = event.result, event.error
        with lock:
            left[0] -= 1
            if not left[0]:
                done.set()

    if not arg_tuples:
        return []
    for i, args in enumerate(arg_tuples):
        executor.call(fn, args, functools.partial(on_done, i))
    if not done.wait(timeout):
        raise TimeoutError(f"{left[0]} of {len(arg_tuples)} jobs did not finish within {timeout} s")
    failed = next((e for e in errors if e), None)
    if failed:
        raise RuntimeError(failed)
    return results


class ExecutorJobs:
    """An experiment's `Jobs` (lab/experiments/base.py) on an executor's workers: the page's, or, given none, a
    LocalExecutor of one worker per core started at the first call and stopped by `close()` (`lab run`)."""

    def __init__(self, executor: "Executor | None" = None):
        self._executor, self._own = executor, executor is None

    @property
    def size(self) -> int:
        """The processes the jobs are spread over: the executor's workers (one per core before it starts)."""
        return self._executor.size if self._executor is not None else os.cpu_count() or 1

    def __call__(self, fn: Callable, arg_tuples: list[tuple], timeout: float | None = None) -> list:
        if self._executor is None:
            self._executor = LocalExecutor()
        return map_jobs(self._executor, fn, arg_tuples, timeout)

    def close(self) -> None:
        """Stop the workers this started; an executor it was given is left running."""
        if self._own and self._executor is not None:
            self._executor.close()
            self._executor = None


_ids = itertools.count(1)


def next_run_id() -> int:
    """A run id unique in this process."""
    return next(_ids)


@dataclass(eq=False)
class Worker:
    """One worker process, the pipe to it and the runs it holds."""

    index: int
    process: subprocess.Popen
    conn: Connection
    handles: dict[int, RunHandle | JobHandle] = field(default_factory=dict)
    lock: threading.Lock = field(default_factory=threading.Lock)
    alive: bool = True

    def send(self, message: tuple) -> None:
        """Send a message to the worker process, dropped if it has died (its reader reports its runs)."""
        with self.lock:
            if not self.alive:
                return
            try:
                self.conn.send(message)
            except (OSError, ValueError):  # the worker is gone: its reader reports the runs
                pass


class LocalExecutor:
    """A pool of worker processes on this machine; a worker that dies is replaced and its runs report why."""

    def __init__(self, workers: int | None = None, imports: tuple[str, ...] = ()):
        """`imports`: modules every worker imports before it computes (a plugin that registers plants, algorithms
        or lessons of its own); the workers see the caller's sys.path."""
        self.size = workers or os.cpu_count() or 1
        self.imports = tuple(imports)
        self.lock = threading.Lock()
        self.closing = False
        self.readers: list[threading.Thread] = []
        self.workers = [self._start_worker(i) for i in range(self.size)]

    def _start_worker(self, index: int) -> Worker:
        """`python -m lab.compute.worker FD` on one end of a socket pair: a fresh interpreter (not a fork of a process with
        threads, and not a re-import of the caller's main module as multiprocessing's spawn does)."""
        ours, theirs = socket.socketpair()
        env = {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in sys.path if p)}
        process = subprocess.Popen([sys.executable, "-m", "lab.compute.worker", str(theirs.fileno()), *self.imports],
                                   pass_fds=[theirs.fileno()], stdin=subprocess.DEVNULL, env=env)
        theirs.close()
        w = Worker(index, process, Connection(ours.detach()))
        reader = threading.Thread(target=self._read, args=(w,), name=f"lab-worker-{index}-reader", daemon=True)
        reader.start()
        self.readers.append(reader)
        return w

    def submit(self, request: RunRequest, on_event: Callable[[Event], None]) -> RunHandle:
        """Start the run on the worker with the fewest runs; its events come to `on_event` from that worker's reader
        thread."""
        with self.lock:
            if self.closing:
                raise RuntimeError("the executor is closed")
            w = min(self.workers, key=lambda w: (len(w.handles), w.index))
            handle = RunHandle(w, next_run_id(), request, on_event)
            w.handles[handle.id] = handle
        w.send(("start", handle.id, request))
        return handle

    def call(self, fn: Callable, args: tuple, on_done: Callable[[JobDone], None]) -> JobHandle:
        """Call fn(*args) on the worker with the fewest runs and jobs (see Executor.call)."""
        with self.lock:
            if self.closing:
                raise RuntimeError("the executor is closed")
            w = min(self.workers, key=lambda w: (len(w.handles), w.index))
            handle = JobHandle(next_run_id(), on_done)
            w.handles[handle.id] = handle
        w.send(("job", handle.id, fn, args))
        return handle

    @property
    def runs(self) -> int:
        """Runs submitted and not finished, over all workers."""
        return sum(len(w.handles) for w in self.workers)

    def _read(self, w: Worker) -> None:
        while True:
            try:
                event = w.conn.recv()
            except (EOFError, OSError):
                break
            handle = w.handles.get(event.run_id)
            if handle is None:
                continue
            if isinstance(event, (Finished, JobDone)):
                with self.lock:
                    w.handles.pop(event.run_id, None)
            try:
                handle._deliver(event)
            except Exception:  # a consumer's bug must not stop the stream of the other runs
                traceback.print_exc(file=sys.stderr)
        self._lost(w)

    def _lost(self, w: Worker) -> None:
        """The worker's pipe closed: at shutdown, the end; otherwise it died, its runs say so and it is replaced."""
        try:
            w.process.wait(5)
        except subprocess.TimeoutExpired:
            w.process.kill()
            w.process.wait(5)
        w.conn.close()
        with self.lock:
            w.alive = False
            handles, w.handles = list(w.handles.values()), {}
            if not self.closing:
                self.workers[self.workers.index(w)] = self._start_worker(w.index)
        for h in handles:
            try:
                h._lost(f"the worker computing this stopped (exit code {w.process.returncode}); what it recorded "
                        "so far is in its folder")
            except Exception:
                traceback.print_exc(file=sys.stderr)

    def close(self, timeout: float = 30.0) -> None:
        """Finish every run still computing (as interrupted), then stop the workers."""
        with self.lock:
            self.closing = True
            workers = list(self.workers)
        for w in workers:
            w.send(("stop",))
        for w in workers:
            try:
                w.process.wait(timeout)
            except subprocess.TimeoutExpired:
                w.process.kill()
                w.process.wait(5)
        for reader in self.readers:
            reader.join(10)
