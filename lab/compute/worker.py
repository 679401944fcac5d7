"""A worker process: computes the runs its executor sends (lab/compute/executor.py), each a `runner.Run`, fairly.

Scheduling, between slices:
1. every message from the executor is applied (new runs, credit, acks, cancellations: a cancelled run stops
   before the next slice of any run);
2. a run waiting for its first iterate goes first: a learner who just moved a slider waits for at most one slice
   of the run computing, never for a whole run. Among several waiting starts, the one expected to be quickest
   goes first (its lesson's last start times, measured here), less the time it has waited: a cheap start (a DP
   sweep) is not queued behind an expensive one (LSPI's first policy evaluation), and none waits for ever;
3. then round-robin over the runs that may compute (credit left, fewer than WINDOW batches unacknowledged): each
   computes for one slice of SLICE_S seconds (at least one iterate), then the next run's turn.
So with R runs on a worker, a run gets about 1/R of it, whatever the others' sizes. A single iterate is never
split: a run whose one iterate takes seconds (a huge grid's sweep) holds its worker that long; the page's grid cap
and the budget (lab/spec/budget.py) bound it before it starts.

The worker ignores Ctrl-C and SIGTERM (its server decides when to stop and finishes the runs through it); when
its pipe closes it finishes every run as interrupted and exits.
"""

import importlib
import signal
import sys
import time
import traceback
from collections import deque
from dataclasses import dataclass
from multiprocessing.connection import Connection

from lab.algorithms.errors import AlgorithmError
from lab.algorithms.evaluation import Rollout
from lab.algorithms.iterate import Iterate
from lab.compute.executor import WINDOW, Batch, Failure, Finished, JobDone, RunRequest
from lab.experiments import EXTRAS
from lab.runs.runner import STOPS, Run

SLICE_S = 0.03


@dataclass(eq=False)
class Slot:
    id: int
    request: RunRequest
    credit: float
    run: Run | None = None  # once its first iterate is asked for
    in_flight: int = 0
    sent: int = 0  # history entries already sent
    snapshots_sent: int = 0  # snapshot iterates already sent
    rollout: Rollout | None = None  # the last rollout sent
    compute_s: float = 0.0
    submitted: float = 0.0  # when the start message came (perf_counter)

    @property
    def kind(self) -> tuple[str, str]:
        """(lesson, algorithm): what the scheduler learns a run's start-up time by."""
        return self.request.lesson_id, self.request.config.algorithm.name

    def may_compute(self) -> bool:
        """The run may take a slice now: it has not started, or it has credit from its page, room in its window of
        unacknowledged batches and has not stopped."""
        window = self.in_flight < WINDOW or not self.request.acks
        return self.run is None or (self.credit >= 1 and window and not self.run.stopped)


def _reason(err: BaseException, config) -> tuple[str, str | None, bool]:
    """(what to tell the learner, the config key that avoids it, whether it is a bug of the lab)."""
    if isinstance(err, STOPS):
        key = config.spec.remedy(err) if isinstance(err, AlgorithmError) else None
        return str(err) or type(err).__name__, key, False
    traceback.print_exception(err, file=sys.stderr)
    return (f"an internal error of the lab ({type(err).__name__}: {err}); the server's log has the details", None,
            True)


class Scheduler:
    """One worker's runs and jobs, over the pipe to its executor: messages applied as they come, jobs and runs' slices
    taking turns, the runs in a fair rotation."""
    def __init__(self, conn):
        self.conn = conn
        self.slots: dict[int, Slot] = {}
        self.turns: deque[int] = deque()
        self.jobs: deque[tuple] = deque()  # (job id, function, args): called one at a time between slices
        self.start_s: dict[tuple[str, str], float] = {}  # (lesson, algorithm) → recent seconds to a first iterate

    # -- messages ---------------------------------------------------------------------------
    def apply(self, message: tuple) -> bool:
        """Apply one message; False for the last one (stop)."""
        kind, *args = message
        if kind == "stop":
            return False
        if kind == "start":
            run_id, request = args
            self.slots[run_id] = Slot(run_id, request, request.credit, submitted=time.perf_counter())
            self.turns.append(run_id)
            return True
        if kind == "job":
            self.jobs.append(tuple(args))
            return True
        slot = self.slots.get(args[0])
        if slot is None:
            return True  # the run has ended meanwhile
        if kind == "limit":
            slot.credit = args[1]
        elif kind == "grant":
            slot.credit += args[1]
        elif kind == "ack":
            slot.in_flight = max(0, slot.in_flight - 1)
        elif kind == "cancel":
            self.end(slot, interrupted=True)
        return True

    def send(self, event) -> None:
        """An event to the executor."""
        self.conn.send(event)

    # -- computing ----------------------------------------------------------------------------
    def next_slot(self) -> Slot | None:
        """The run to compute next: a run not yet started (the one expected to start soonest), else the next in the
        rotation that may compute; None when none may."""
        now = time.perf_counter()
        waiting = [slot for slot in self.slots.values() if slot.run is None]
        if waiting:
            return min(waiting, key=lambda s: self.start_s.get(s.kind, 0.0) - (now - s.submitted))
        for _ in range(len(self.turns)):
            run_id = self.turns[0]
            self.turns.rotate(-1)
            slot = self.slots.get(run_id)
            if slot is not None and slot.may_compute():
                return slot
        return None

    def start(self, slot: Slot) -> None:
        """Create the run (an error is reported as a Failure and a Finished) and compute its first slice; the time it
        took updates the start-up estimate of its kind."""
        r = slot.request
        t0 = time.perf_counter()
        try:
            # recall: a page draws, and may recall
            slot.run = Run(r.lesson_id, r.config, r.out_dir, recall=r.acks, source=r.source)
        except Exception as err:
            self._fail(slot, "start", err)
            self.drop(slot)
            self.send(Finished(slot.id))
            return
        slot.compute_s = time.perf_counter() - t0
        self.compute(slot, first=True)
        took = time.perf_counter() - t0
        self.start_s[slot.kind] = 0.5 * (self.start_s.get(slot.kind, took) + took)

    def compute(self, slot: Slot, first: bool = False) -> None:
        """One slice: iterates until SLICE_S has passed, the credit is spent or the run ends."""
        run, r = slot.run, slot.request
        assert run is not None
        end = time.perf_counter() + SLICE_S
        iterates: list[Iterate] = []
        while True:
            t0 = time.perf_counter()
            try:
                it = run.step()
            except Exception as err:
                self._fail(slot, "start" if first else "run", err)
                self.end(slot, interrupted=True)
                return
            slot.compute_s += time.perf_counter() - t0
            if it is not None:
                slot.credit = max(0.0, slot.credit - 1)  # a start computes its first iterate even with no credit
                if r.every_iterate or not iterates:
                    iterates.append(it)
                else:
                    iterates[-1] = it
            over_time = not run.stopped and slot.compute_s > r.max_run_s
            if run.stopped or over_time or slot.credit < 1 or time.perf_counter() >= end:
                break
        if r.acks:  # a consumer that draws: the slice's snapshots rolled out at once, the batch carries their returns
            t0 = time.perf_counter()  # (one that only collects gets them in the summary: one rollout batch a run)
            try:
                run.settle()
            except Exception as err:
                self._fail(slot, "start" if first else "run", err)
                self.end(slot, interrupted=True)
                return
            slot.compute_s += time.perf_counter() - t0
        history = run.history[slot.sent:]
        slot.sent = len(run.history)
        snapshots = run.snapshots[slot.snapshots_sent:]
        slot.snapshots_sent = len(run.snapshots)
        rollout = run.rollout if run.rollout is not slot.rollout else None
        slot.rollout = run.rollout
        slot.in_flight += 1
        extras = {name: EXTRAS[name](run.exp) for name in r.extras} if first else None
        self.send(Batch(slot.id, first, len(history), iterates, history, rollout, run.stopped or over_time,
                        run.converged, slot.compute_s, extras, snapshots))
        if over_time:
            run.stopped = True
            self.send(Failure(slot.id, "over_time", f"{slot.compute_s:.1f} s of computing", compute_s=slot.compute_s))
            self.end(slot, interrupted=True)
        elif run.stopped:
            self.end(slot, interrupted=False)

    def call(self, job_id: int, fn, args: tuple) -> None:
        """One job: fn(*args), its result or its error sent back."""
        try:
            event = JobDone(job_id, fn(*args))
        except Exception as err:
            traceback.print_exception(err, file=sys.stderr)
            event = JobDone(job_id, error=f"{type(err).__name__}: {err}")
        self.send(event)

    def _fail(self, slot: Slot, during: str, err: BaseException) -> None:
        reason, remedy, bug = _reason(err, slot.request.config)
        self.send(Failure(slot.id, during, reason, remedy, bug, slot.compute_s))

    def end(self, slot: Slot, interrupted: bool) -> None:
        """Finish the run into its folder (summary.json, params.npz, run.rrd) and forget it."""
        self.drop(slot)
        if slot.run is None:
            self.send(Finished(slot.id))
            return
        try:
            summary, error = slot.run.finish(interrupted=interrupted), None
        except Exception as err:
            summary, error = None, str(err)
            if not isinstance(err, OSError):
                traceback.print_exception(err, file=sys.stderr)
        self.send(Finished(slot.id, summary, error))

    def drop(self, slot: Slot) -> None:
        """Forget a run (it has ended or failed)."""
        self.slots.pop(slot.id, None)
        if slot.id in self.turns:
            self.turns.remove(slot.id)

    def close(self) -> None:
        """The worker stops: waiting jobs are answered with an error and every run is ended with its files written."""
        for job_id, *_ in self.jobs:
            try:
                self.send(JobDone(job_id, error="the worker was stopped before it ran this"))
            except (OSError, ValueError):
                pass
        for slot in list(self.slots.values()):
            try:
                self.end(slot, interrupted=True)
            except (OSError, ValueError):  # the pipe is gone: the files are written all the same
                pass

    # -- the loop -------------------------------------------------------------------------------
    def serve(self) -> None:
        """The worker's loop until the stop message: read the messages, call a job, compute a slice of the next run."""
        try:
            while True:
                busy = bool(self.jobs) or any(s.may_compute() for s in self.slots.values())
                if self.conn.poll(0 if busy else None):
                    while True:
                        if not self.apply(self.conn.recv()):
                            return
                        if not self.conn.poll(0):
                            break
                if self.jobs:  # a job, then a slice: jobs and runs take turns
                    self.call(*self.jobs.popleft())
                slot = self.next_slot()
                if slot is None:
                    continue
                if slot.run is None:
                    self.start(slot)
                else:
                    self.compute(slot)
        except (EOFError, OSError):
            pass
        finally:
            self.close()


def warm_up_compiled() -> None:
    """Pay numba's start-up now (its import, its first call, the caches of the sweeps and the rollouts a run uses),
    in a process that will compute many runs: a worker of the page, a sweep or a class's grading, before its first
    run asks for anything. A tiny fuzzy Q-iteration and one greedy step run compiled, so that every kernel they
    call is loaded (or, on a fresh installation, compiled once for all processes) with the types a run gives it."""
    from itertools import islice

    import numpy as np

    from lab.algorithms import q_iteration
    from lab.algorithms.problem import Problem
    from lab.approximators import Grid, Interpolation
    from lab.compiled import ROLLOUT_STEPS
    from lab.compiled.rollouts import greedy_rollouts, rollout_plan
    from lab.systems import PLANTS

    for plant in [P() for P in PLANTS.values() if P.compiled_step in ROLLOUT_STEPS]:
        basis = Interpolation(Grid(plant.x_low, plant.x_high, (3,) * len(plant.x_low)))
        actions = np.array([[float(plant.u_low[0])], [0.0]])
        problem = Problem(plant, lambda x, u, x_next: np.zeros(len(x)), 0.9, actions)
        theta = next(islice(q_iteration.run(problem, basis, compiled=True), 1)).theta
        plan = rollout_plan(plant, basis)
        x0 = np.zeros((1, len(plant.x_low)))
        greedy_rollouts(np.ascontiguousarray(theta)[None], x0, 1, actions[:, 0], plan.plant_kind, plan.plant,
                        plan.hold, plan.basis, plan.active, np.empty((1, 2, x0.shape[1])), np.empty((1, 1)))


def main(conn) -> None:
    """A worker process: deaf to Ctrl-C and SIGTERM (its executor stops it), the compiled code warmed up, then its
    scheduler."""
    for s in (signal.SIGINT, signal.SIGTERM):
        signal.signal(s, signal.SIG_IGN)
    warm_up_compiled()  # once per worker: its runs' sweeps and rollouts then take the compiled paths
    Scheduler(conn).serve()
    conn.close()


if __name__ == "__main__":  # python -m lab.compute.worker FD [MODULE...]: started by lab.compute.executor.LocalExecutor
    for module in sys.argv[2:]:
        importlib.import_module(module)
    main(Connection(int(sys.argv[1])))
