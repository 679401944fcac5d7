"""The page's copy of a run that computes in a worker: what `runner.Run` shows a view, fed by the worker's batches.

A view reads `config`, `exp` (built here too, lazily, for drawing: Q on the plot grid, the LQR analyses),
`history`, `last`, `rollout`, `stopped`, `converged`, `interrupted`, `summary` and `recording`, as it would read a
`Run`; the iterates and the recording are the worker's.
"""

import threading
import time
from pathlib import Path

from lab.algorithms.evaluation import Rollout
from lab.algorithms.iterate import Iterate
from lab.compute.executor import Batch, RunHandle, RunRequest
from lab.experiments import make_experiment


class RemoteRun:
    def __init__(self, request: RunRequest, mode: str):
        self.lesson_id, self.config = request.lesson_id, request.config
        self.exp = make_experiment(request.config)
        self.out_dir = Path(request.out_dir)
        self.recording = self.out_dir / "run.rrd"
        self.handle: RunHandle | None = None
        self.mode = mode  # "max", "paced" or "paused": what the worker was last told
        self.history: list[dict] = []
        self.last: Iterate | None = None
        self.rollout: Rollout | None = None
        self.stopped = self.converged = self.interrupted = False
        self.summary: dict | None = None
        self.extras: dict = {}  # what the view asked the worker to evaluate once (View.extras)
        self.snapshots: dict[int, Iterate] = {}  # k → the snapshot iterates the worker kept (the recall slider's)
        self.compute_s = 0.0
        self.received = self.granted = 0  # iterates computed, iterates asked for (paced speeds)
        self.t0 = time.perf_counter()
        self._written = self._wanted_gone = self._released = False
        self._lock = threading.Lock()

    def apply(self, batch: Batch) -> list:
        """Take in one batch; returns its iterates (what the view draws)."""
        self.history.extend(batch.history)
        if batch.extras:
            self.extras = batch.extras
        self.received += batch.steps
        self.snapshots.update((it.k, it) for it in batch.snapshots)
        if batch.iterates:
            self.last = batch.iterates[-1]
        if batch.rollout is not None:
            self.rollout = batch.rollout
        self.stopped, self.converged, self.compute_s = batch.stopped, batch.converged, batch.compute_s
        return batch.iterates

    def end(self, summary: dict | None) -> None:
        self.stopped = True
        self.summary = summary
        if summary is not None:
            self.interrupted = bool(summary.get("interrupted"))
            self.history = summary["history"]  # with the final greedy return, evaluated after the last batch

    # -- the disk budget: a run's folder is the tab's until its files are written and no tab shows it -------------
    def written(self) -> bool:
        """Its worker wrote its files (any thread); True when it is now free for the disk budget."""
        with self._lock:
            self._written = True
            return self._free()

    def unwanted(self) -> bool:
        """The tab no longer shows it (superseded, another lesson, the tab closed); True when now free."""
        with self._lock:
            self._wanted_gone = True
            return self._free()

    def _free(self) -> bool:
        if self._written and self._wanted_gone and not self._released:
            self._released = True
            return True
        return False
