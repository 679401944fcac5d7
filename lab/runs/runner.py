"""Runs: lesson config → iterates → recording → summary.json and params.npz.

`Run` advances one iterate at a time, so that the headless CLI (as fast as it can) and a
browser session (paced, paused, stepped) drive the same code. `run_lesson` is the headless loop.
"""

import errno
import platform
import shutil
import time
from dataclasses import replace
from functools import lru_cache
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

import numpy as np

from lab.algorithms.errors import AlgorithmError
from lab.algorithms.evaluation import Rollout
from lab.algorithms.iterate import Iterate
from lab.common.files import (
    OutputError,
    npz_bytes,
    prepare_output,
    remove_if_empty,
    strict_json,
    write_atomic,
)
from lab.common.signals import check as check_signals
from lab.common.signals import deferred_signals, exit_code, stop_behind
from lab.experiments import make_experiment
from lab.experiments.base import Jobs, serial_jobs
from lab.package import __version__
from lab.runs.progress import Progress
from lab.runs.recording import CLOSE_TIMEOUT_S, FULL_DISK_CLOSE_S, RunRecorder
from lab.spec import sources

# Snapshot iterates held for one batched rollout at most this many bytes of θ (then rolled out at once).
UNEVALUATED_BYTES = 64 << 20
# The snapshot iterates a page's run keeps for recall (its timeline) and records θ of, at most this many bytes of θ in
# all: past it, later snapshots keep only their maps and returns (the last iterate is always on the page).
RECALL_BYTES = 16 << 20

# What stops a run without being a bug: the algorithm's typed stops, numerical breakdowns, memory, the disk.
DISK_CHECK_S = 0.25
DISK_RESERVE_BYTES = 8 << 20  # below this free, a run stops while its summary and parameters still fit


def rollout_signals(system) -> tuple[tuple[str, str], ...]:
    """(name, unit) of each state and input of the plant: the recording's rollout charts, one each (none for a
    problem that is not a plant, e.g. the function-approximation lesson's Rosenbrock)."""
    if not system.rollouts:
        return ()
    return (*zip(system.state_names, system.state_units), *zip(system.input_names, system.input_units))


class DiskFull(OutputError):
    """The disk filled during the run: it stopped, its files written if they fit."""


STOPS = (AlgorithmError, np.linalg.LinAlgError, MemoryError, OSError)

PACKAGES = ("numpy", "scipy", "control", "pydantic", "mujoco", "rerun-sdk", "viser")


@lru_cache(maxsize=1)
def _versions() -> tuple[tuple[str, str], ...]:
    out = {"python": platform.python_version(), "bellman-lab": __version__}
    for name in PACKAGES:
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            out[name] = "not installed"
    return tuple(out.items())


def versions() -> dict[str, str]:
    """The versions a run records (looked up once per process: importlib.metadata takes ~25 ms)."""
    return dict(_versions())


@lru_cache(maxsize=1)
def _snapshot_iterates(up_to: int = 10**7) -> frozenset[int]:
    out, m = set(), 1
    while m <= up_to:
        out.add(m)
        m = m + 1 if m < 4 else int(np.ceil(m * 1.4))
    return frozenset(out)


def snapshot_schedule(k: int) -> bool:
    """Iterates at which V, the policy and the greedy return are recorded: 1, 2, 3, 4, 6, 9, 13, ... (×1.4)."""
    return k in _snapshot_iterates()


def default_out_dir(lesson_id: str, runs_dir: Path = Path("runs"), tag: str = "") -> Path:
    """runs/<time>-<lesson>[-tag]: where a run goes when no folder is given."""
    stamp = time.strftime("%Y%m%d-%H%M%S")
    return runs_dir / f"{stamp}-{lesson_id}{'-' + tag if tag else ''}"


class Run:
    """One run of a lesson's algorithm, recorded to out_dir/run.rrd, finished into summary.json + params.npz."""

    def __init__(self, lesson_id: str, config, out_dir: Path, recall: bool = False, source: tuple = ()):
        """recall: keep the snapshot iterates (and record their θ) for a page's timeline; a headless run has no use
        for them (they would cost a grading run ~20 % more time and 2.5 × the recording).
        source: the lesson's published numbers (lab/spec/sources.py), set beside the run's in summary.json's `source`."""
        self.lesson_id, self.config, self.recall, self.source = lesson_id, config, recall, tuple(source)
        self._wanted_iterates = sources.wanted_iterates(self.source)
        self.kept_iterates: dict[int, Iterate] = {}  # the iterates the source entries read
        self.exp = make_experiment(config)
        self.out_dir = prepare_output(Path(out_dir), force=True)
        self.history: list[dict] = []
        self.last: Iterate | None = None
        self.rollout: Rollout | None = None  # the greedy rollout at the last evaluated snapshot
        self._unevaluated: list[tuple[dict, Iterate]] = []  # snapshots whose rollout `settle` has still to compute
        self._unevaluated_bytes = 0
        self.snapshots: list[Iterate] = []  # the snapshot iterates kept for recall (θ, no trajectories)
        self._snapshot_bytes = 0
        self.timing = dict.fromkeys(("algorithm_s", "evaluation_s", "recording_s", "writing_s"), 0.0)
        self.stopped = self.converged = self.interrupted = False
        self.stopped_by: tuple[str, str] | None = None  # (state, why): Experiment.stop_reason
        self.summary: dict | None = None
        self.t0 = time.perf_counter()
        self._next_disk_check = 0.0
        self.disk_full = False  # found full: the recording is given little time to finish (lab/runs/recording.py)
        try:
            self.recorder = RunRecorder(self.out_dir / "run.rrd", name=lesson_id, config=config.model_dump(mode="json"),
                                        versions=versions(), layout=self.exp.layout, eye=self.exp.system.recording_eye,
                                        timeline=config.spec.family.timeline, signals=rollout_signals(self.exp.system))
        except Exception as err:
            remove_if_empty(self.out_dir)
            raise OutputError(f"could not start the recording in {self.out_dir}: {err}") from None
        try:
            self._iterates = self.exp.iterates()
        except BaseException:
            self.recorder.discard()
            remove_if_empty(self.out_dir)
            raise
        self.start_s = time.perf_counter() - self.t0  # the plant, the folder and the recording's header

    @property
    def recording(self) -> Path:
        """Where the run's .rrd file is (written as run.rrd.part, renamed to it once finalized)."""
        return self.recorder.path

    def step(self) -> Iterate | None:
        """Advance one iterate, record it; None once the stopping rule (or the algorithm) has ended the run.

        A snapshot's greedy rollout is left to `settle`, which rolls out every snapshot since its last call at
        once: the consumer calls it when it needs the returns (the worker at the end of each slice; `finish`)."""
        if self.stopped:
            return None
        self._check_disk()
        t0 = time.perf_counter()
        it = next(self._iterates, None)
        t1 = time.perf_counter()
        self.timing["algorithm_s"] += t1 - t0
        if it is None:
            self.stopped = self.converged = True  # the algorithm ran to its own end
            if self.last is not None:
                self.stopped_by = self.exp.stop_reason(self.last, ended=True)
            return None
        self.last = it
        if it.k in self._wanted_iterates:
            self.kept_iterates[it.k] = it
        entry = {"k": it.k, "delta": it.delta, **it.diagnostics}
        if it.label:
            entry["label"] = it.label
        self.history.append(entry)
        self.recorder.log_iterate(it)
        self.exp.record_iterate(self.recorder, it)
        if self.exp.done(it):
            self.stopped = True
            self.converged = self.exp.is_control and it.delta <= self.config.algorithm.tol
            self.stopped_by = self.exp.stop_reason(it)
        self._snapshot(it, force=self.stopped)  # the last iterate too, so that it is rolled out with the others
        self.timing["recording_s"] += time.perf_counter() - t1
        if self._unevaluated_bytes > UNEVALUATED_BYTES:
            self.settle()
        return it

    def _close_timeout(self) -> float:
        return FULL_DISK_CLOSE_S if self.disk_full else CLOSE_TIMEOUT_S

    def _check_disk(self) -> None:
        """Stop at the first sign of a full disk (checked every DISK_CHECK_S), while the run's summary and
        parameters still fit: the recording's writer cannot say that its writes fail."""
        now = time.monotonic()
        if now < self._next_disk_check:
            return
        self._next_disk_check = now + DISK_CHECK_S
        free = shutil.disk_usage(self.out_dir).free
        if free < DISK_RESERVE_BYTES:
            self.disk_full = True
            raise DiskFull(f"no space left on the disk of {self.out_dir} ({free / 2**20:.1f} MiB free): the run "
                           f"stopped at iteration {self.last.k if self.last else 0}")

    def _snapshot(self, it: Iterate, force: bool = False) -> None:
        """V and the policy at the scheduled iterates (and at the end); their greedy return is `settle`'s."""
        exp = self.exp
        if not exp.is_control or not (force or snapshot_schedule(it.k)):
            return
        if it.theta is not None and it.theta.base is not None and it.theta.base.nbytes > it.theta.nbytes:
            it = replace(it, theta=it.theta.copy())  # kept for a while: not as a view pinning a block of iterates
        exp.record_snapshot(self.recorder, it)
        self.history[-1].update(exp.compare_to_reference(self.recorder, it))
        self._unevaluated.append((self.history[-1], it))
        self._unevaluated_bytes += 0 if it.theta is None else it.theta.nbytes
        if self.recall and it.theta is not None and self._snapshot_bytes + it.theta.nbytes <= RECALL_BYTES:
            self.recorder.tensor("snapshots/theta", it.k, it.theta, ["feature", "column"])
            self.snapshots.append(Iterate(k=it.k, delta=it.delta, theta=it.theta, diagnostics=it.diagnostics))
            self._snapshot_bytes += it.theta.nbytes

    def settle(self) -> None:
        """Roll out the snapshot iterates not yet evaluated, all at once; record and note their returns."""
        if not self._unevaluated:
            return
        t0 = time.perf_counter()
        entries, its = zip(*self._unevaluated)
        self._unevaluated, self._unevaluated_bytes = [], 0
        rollouts = self.exp.evaluate_iterates(list(its))
        for entry, it, ro in zip(entries, its, rollouts):
            self.recorder.log_evaluation(it.k, ro)
            entry["return"] = ro.discounted_return
        self.rollout = rollouts[-1]
        self.timing["evaluation_s"] += time.perf_counter() - t0

    def finish(self, interrupted: bool = False) -> dict:
        """Evaluate the last iterate, write summary.json and params.npz, close the recording. Idempotent.

        Ctrl-C and SIGTERM wait until the files are written. Each file is written whole or not at all; if the
        folder cannot take them (a full disk), none of the three is left and OutputError says why."""
        if self.summary is not None:
            return self.summary
        with deferred_signals():
            return self._finish(interrupted)

    def _finish(self, interrupted: bool) -> dict:
        exp, cfg, last = self.exp, self.config, self.last
        self.interrupted = interrupted
        try:
            evaluation = {"return": None, "success": None, "time_to_goal_s": None,
                          "initial_state": cfg.evaluation.initial_state if exp.is_control else None}
            extra = {}
            if exp.is_control and last is not None and not interrupted and "return" not in self.history[-1] \
                    and not any(entry is self.history[-1] for entry, _ in self._unevaluated):
                self._snapshot(last, force=True)  # the final iterate is always evaluated
            self.settle()
            t0 = time.perf_counter()
            if exp.is_control and last is not None and not interrupted:
                ro = self.rollout
                self.recorder.log_rollout(ro, exp.system.state_names, exp.system.input_names, exp.system.drawing(ro.x))
                evaluation.update({"return": ro.discounted_return, "success": ro.success,
                                   "time_to_goal_s": ro.time_to_goal_s})
                t_final = time.perf_counter()
                extra = exp.record_final(self.recorder, last, ro)  # e.g. the region of attraction: evaluation
                self.timing["evaluation_s"] += time.perf_counter() - t_final
                t0 += time.perf_counter() - t_final
            elif last is not None and not interrupted:  # a run judged otherwise (MPC's closed loop is the run)
                t_final = time.perf_counter()
                extra = exp.record_final(self.recorder, last)
                self.timing["evaluation_s"] += time.perf_counter() - t_final
                t0 += time.perf_counter() - t_final
            if not exp.is_control and any("validation_mse" in h for h in self.history):  # the approximation lesson
                evaluation["validation_mse"] = {h["label"]: h["validation_mse"] for h in self.history}
            stopped_by = None if interrupted or self.stopped_by is None else dict(zip(("state", "why"), self.stopped_by))
            t1 = time.perf_counter()
            write_atomic(self.out_dir / "params.npz", npz_bytes(exp.params(last)))
            self.recorder.close(self._close_timeout())
            t2 = time.perf_counter()
            self.timing["recording_s"] += t1 - t0
            self.timing["writing_s"] += t2 - t1
            self.summary = {
                "lesson": self.lesson_id,
                "algorithm": cfg.algorithm.name,
                "config": cfg.model_dump(mode="json"),
                "seed": cfg.seed,
                "iterations": last.k if last else 0,
                "converged": bool(self.converged),
                "interrupted": interrupted,
                "stopped_by": stopped_by,
                "history": self.history,
                "evaluation": evaluation,
                "wall_time_s": t2 - self.t0,
                "timing": {**self.timing, "starting_s": self.start_s},
                "versions": versions(),
                "recording": str(self.recording),
                **extra,
            }
            if self.kept_iterates:
                self.summary["iterates"] = {str(k): exp.named_parameters(it) for k, it in self.kept_iterates.items()}
            if self.source:
                self.summary["source"] = sources.compare(self.source, self.summary)
            write_atomic(self.out_dir / "summary.json", strict_json(self.summary).encode())
        except OSError as err:
            if err.errno == errno.ENOSPC:
                self.disk_full = True
            try:
                self.recorder.close(self._close_timeout())
            except OSError:
                pass  # reported below
            for name in ("summary.json", "params.npz", "run.rrd"):
                (self.out_dir / name).unlink(missing_ok=True)
            raise OutputError(f"could not write the run into {self.out_dir}: {err.strerror or err}") from None
        finally:
            try:
                self.recorder.close(self._close_timeout())
            except OSError:
                pass  # reported above
        return self.summary

    def close(self) -> None:
        """Abandon the run (e.g. a new slider value): finalize what was recorded so far."""
        if self.summary is None:
            self.finish(interrupted=True)


class Interrupted(Exception):
    """Ctrl-C or SIGTERM during a headless run; its files are written and hold every iterate so far
    (`summary` is None when the signal came before the run existed: nothing was written)."""

    def __init__(self, summary: dict | None, signal: KeyboardInterrupt, complete: bool = False):
        super().__init__("interrupted")
        self.summary, self.complete = summary, complete  # complete: the run had ended; its files are whole
        self.code = exit_code(signal)
        self.reason = "terminated (SIGTERM)" if self.code == 143 else "interrupted"


def run_lesson(lesson_id: str, config, out_dir: Path, show_progress: bool = True, source: tuple = (),
               jobs: Jobs = serial_jobs) -> Run:
    """Run to the stopping rule as fast as possible; raises Interrupted on Ctrl-C and SIGTERM. `jobs`: where the
    experiment's `prepare` spreads its work (`lab run` passes a pool of one process per core)."""
    try:
        run = Run(lesson_id, config, out_dir, source=source)
    except KeyboardInterrupt as stop:
        raise Interrupted(None, stop) from None
    progress = Progress(lesson_id, enabled=show_progress)
    try:
        run.exp.prepare(jobs)
        while (it := run.step()) is not None:
            progress.update(it.k, it.delta)
            check_signals()
    except BaseException as err:
        signal_ = stop_behind(err)
        progress.close()
        if signal_ is None:
            run.finish(interrupted=True)
            raise
        try:
            summary = run.finish(interrupted=True)
        except KeyboardInterrupt:  # a second Ctrl-C while writing: the files are complete all the same
            summary = run.summary
        raise Interrupted(summary, signal_) from None
    progress.close()
    try:
        run.finish()
    except KeyboardInterrupt as stop:  # noted while the files were written: they are complete
        raise Interrupted(run.summary, stop, complete=True) from None
    return run
