"""Runs on a Dask cluster: the executor of `server.py --executor ADDRESS` and `lab sweep --executor ADDRESS`.

Why Dask's distributed scheduler (and not Ray): a run here is a small stateful object that computes in slices
and is asked for more as the page draws, which is exactly a Dask *actor*: it lives on one worker, and its method
calls go straight from this process to that worker (not through the scheduler) and return their results. A
worker runs all its actors' calls on one thread, in the order they come, so runs sharing a worker take turns
slice by slice: the round-robin of the local pool (lab/compute/worker.py), for free. distributed is pure Python (a
scheduler and a worker start in about a second with `dask scheduler` and `dask worker`), where Ray brings a C++
runtime of several processes per node; Ray's streaming generators would push iterates well, but credit, acks
and cancellation need a call back to the run all the same.

How one run goes (`ClusterRun`, on a cluster worker; `_Pump`, a thread here):
1. the pump creates the actor on the worker with the fewest of this executor's runs;
2. it calls `pull(credit)` whenever the run has credit and fewer than WINDOW batches unacknowledged: the actor
   computes one slice (lab.compute.worker.Scheduler's, SLICE_S long, the first iterate always) and returns its events;
3. `cancel` finishes the run as interrupted at the next turn (after the slice computing, if one is);
4. a worker that dies, or an actor call that fails, ends the run with a Failure saying so.

What it needs: every cluster worker has this lab installed (the same version) and the server's runs folder at
the same path (a shared file system), since the run writes its recording where the request says.
"""

import importlib
import math
import sys
import threading
import traceback
import uuid
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from lab.compute.executor import (
    WINDOW,
    Batch,
    Event,
    Executor,
    ExecutorUnavailable,
    Failure,
    Finished,
    JobDone,
    JobHandle,
    LocalExecutor,
    RunHandle,
    RunRequest,
    next_run_id,
)
from lab.compute.worker import Scheduler, warm_up_compiled

CONNECT_S = 10.0


class _Outbox(list):
    def send(self, event) -> None:
        self.append(event)


_WARM_LOCK = threading.Lock()
_warm = False


def warm_up_once() -> None:
    """`warm_up_compiled` once in this cluster worker, before its first run or job: numba and the compiled modules
    are then imported by one thread, never lazily by the worker's actor and task threads at once."""
    global _warm
    with _WARM_LOCK:
        if not _warm:
            warm_up_compiled()
            _warm = True


def _warmed_call(fn: Callable, *args: Any) -> Any:
    warm_up_once()
    return fn(*args)


class ClusterRun:
    """One run on a cluster worker: the local scheduler's slicing of a single run, driven by calls."""

    def __init__(self, run_id: int, request: RunRequest, imports: tuple[str, ...] = ()):
        warm_up_once()
        for module in imports:
            importlib.import_module(module)
        self.id = run_id
        self.outbox = _Outbox()
        self.scheduler = Scheduler(self.outbox)
        self.scheduler.apply(("start", run_id, request))

    def pull(self, credit: float) -> tuple[list[Event], float]:
        """Compute one slice with `credit` iterates allowed (a start computes its first one regardless);
        return the events of the slice and the credit left."""
        slot = self.scheduler.slots.get(self.id)
        if slot is None:
            return self._drain(), 0.0
        slot.credit, slot.in_flight = credit, 0
        if slot.run is None:
            self.scheduler.start(slot)
        else:
            self.scheduler.compute(slot)
        return self._drain(), slot.credit

    def cancel(self) -> list[Event]:
        """Cancel the run on its node and return the events it had left to deliver."""
        self.scheduler.apply(("cancel", self.id))
        return self._drain()

    def _drain(self) -> list[Event]:
        events = list(self.outbox)
        self.outbox.clear()
        return events


@dataclass(eq=False)
class _Node:
    """One cluster worker as RunHandle sees a worker: its runs, and `send` routing messages to their pumps."""

    index: int
    address: str
    handles: dict[int, RunHandle] = field(default_factory=dict)
    pumps: dict[int, "_Pump"] = field(default_factory=dict)

    def send(self, message: tuple) -> None:
        pump = self.pumps.get(message[1])
        if pump is not None:
            pump.message(message)


class _Pump:
    """The thread that asks a run's actor for slices while the run has credit and window left."""

    def __init__(self, executor: "DaskExecutor", node: _Node, handle: RunHandle):
        self.executor, self.node, self.handle = executor, node, handle
        self.credit = handle.request.credit
        self.in_flight = 0
        self.cancelled = False
        self.limited = False  # a `limit` came while a slice computed: the slice's spending does not count
        self.wake = threading.Condition()
        self.thread = threading.Thread(target=self.serve, name=f"lab-cluster-run-{handle.id}", daemon=True)

    def message(self, message: tuple) -> None:
        kind, _, *args = message
        with self.wake:
            if kind == "limit":
                self.credit, self.limited = args[0], True
            elif kind == "grant":
                self.credit += args[0]
            elif kind == "ack":
                self.in_flight = max(0, self.in_flight - 1)
            elif kind == "cancel":
                self.cancelled = True
            self.wake.notify()

    def _may_pull(self) -> bool:
        window = self.in_flight < WINDOW or not self.handle.request.acks
        return self.cancelled or (self.credit >= 1 and window)

    def serve(self) -> None:
        h, client = self.handle, self.executor.client
        future = None
        try:
            with client.as_current():  # an actor's proxy calls through the current client
                future = client.submit(ClusterRun, h.id, h.request, self.executor.imports, actor=True, pure=False,
                                       workers=[self.node.address], allow_other_workers=False,
                                       key=f"lab-run-{h.id}-{uuid.uuid4().hex[:8]}")
                self._pull_until_finished(future.result())
        except Exception as err:  # the worker died, the cluster went away, or the actor failed
            reason = (f"the cluster worker computing this run failed ({type(err).__name__}: {err}); "
                      "what it recorded so far is in its folder")
            for event in (Failure(h.id, "run" if h.started else "start", reason, bug=True), Finished(h.id)):
                self._deliver(event)
        finally:
            if future is not None:
                future.release()
            self.executor._forget(self.node, h.id)

    def _pull_until_finished(self, actor: Any) -> None:
        """`actor`: the run's proxy; its methods return futures."""
        started = False
        while True:
            with self.wake:
                while started and not self._may_pull():
                    self.wake.wait()
                cancelled, asked, self.limited = self.cancelled, self.credit, False
            if cancelled:
                events = actor.cancel().result()
            else:
                events, left = actor.pull(asked).result()
                with self.wake:
                    if not self.limited and not math.isinf(asked):
                        self.credit -= asked - left
            started = True
            for event in events:
                if isinstance(event, Batch):
                    with self.wake:
                        self.in_flight += 1
                self._deliver(event)
                if isinstance(event, Finished):
                    return

    def _deliver(self, event: Event) -> None:
        if isinstance(event, Finished):
            self.executor._forget(self.node, self.handle.id)
        try:
            self.handle._deliver(event)
        except Exception:  # a consumer's bug must not stop the stream of the other runs
            traceback.print_exc(file=sys.stderr)


def open_executor(address: str | None = None, workers: int | None = None,
                  imports: tuple[str, ...] = ()) -> Executor:
    """The local pool of `workers` processes, or, given a scheduler's address, the Dask cluster there."""
    return DaskExecutor(address, imports) if address else LocalExecutor(workers, imports)


class DaskExecutor:
    """Runs on the Dask cluster whose scheduler is at `address` (e.g. tcp://10.0.0.5:8786); one run per actor."""

    def __init__(self, address: str, imports: tuple[str, ...] = (), timeout: float = CONNECT_S):
        try:
            from distributed import Client
        except ImportError:
            raise ExecutorUnavailable("--executor needs Dask's distributed scheduler: pip install -e '.[cluster]'") from None
        try:
            self.client = Client(address, timeout=timeout, set_as_default=False)
        except (OSError, TimeoutError) as err:
            raise ExecutorUnavailable(f"no Dask scheduler answers at {address} ({err})") from None
        workers = sorted(self.client.scheduler_info()["workers"])
        if not workers:
            self.client.close()
            raise ExecutorUnavailable(f"the Dask cluster at {address} has no workers")
        self.address = address
        self.imports = tuple(imports)
        self.nodes = [_Node(i, a) for i, a in enumerate(workers)]
        self.size = len(self.nodes)
        self.lock = threading.Lock()
        self.closing = False
        self.jobs: dict[int, Any] = {}  # job id → its Dask future

    def submit(self, request: RunRequest, on_event: Callable[[Event], None]) -> RunHandle:
        """Start the run on the node with the fewest runs; its events come to `on_event` from a pump thread of its own."""
        with self.lock:
            if self.closing:
                raise ExecutorUnavailable("the executor is closed")
            node = min(self.nodes, key=lambda n: (len(n.handles), n.index))
            handle = RunHandle(node, next_run_id(), request, on_event)
            pump = _Pump(self, node, handle)
            node.handles[handle.id], node.pumps[handle.id] = handle, pump
        pump.thread.start()
        return handle

    def call(self, fn: Callable, args: tuple, on_done: Callable[[JobDone], None]) -> JobHandle:
        """A Dask task: the scheduler places it (any worker, in its task threads) and says when it is done."""
        with self.lock:
            if self.closing:
                raise ExecutorUnavailable("the executor is closed")
            handle = JobHandle(next_run_id(), on_done)
            future = self.client.submit(_warmed_call, fn, *args, pure=False,
                                        key=f"lab-job-{handle.id}-{uuid.uuid4().hex[:8]}")
            self.jobs[handle.id] = future

        def finished(f) -> None:
            with self.lock:
                self.jobs.pop(handle.id, None)
            try:
                event = JobDone(handle.id, f.result())
            except Exception as err:  # the function raised, or its worker died
                event = JobDone(handle.id, error=f"{type(err).__name__}: {err}")
            try:
                handle._deliver(event)
            except Exception:
                traceback.print_exc(file=sys.stderr)

        future.add_done_callback(finished)
        return handle

    @property
    def runs(self) -> int:
        """The runs in progress on every node."""
        return sum(len(n.handles) for n in self.nodes)

    def _forget(self, node: _Node, run_id: int) -> None:
        with self.lock:
            node.handles.pop(run_id, None)
            node.pumps.pop(run_id, None)

    def close(self, timeout: float = 30.0) -> None:
        """Finish every run still computing (as interrupted), then leave the cluster (which goes on)."""
        with self.lock:
            self.closing = True
            pumps = [p for n in self.nodes for p in n.pumps.values()]
        for p in pumps:
            p.message(("cancel", p.handle.id))
        for p in pumps:
            p.thread.join(timeout)
        with self.lock:
            jobs = list(self.jobs.values())
        for future in jobs:
            future.cancel()
        self.client.close()
