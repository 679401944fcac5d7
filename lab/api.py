"""The lab from Python, for notebooks and scripts: `lab.run` a lesson with some settings changed and get its
result back as an object; `lab.sweep` runs the cross product of settings in parallel; `lab.lessons()` (the lessons
package, called) lists the lessons; `lab.plant` builds a plant by name. `lab run` and `lab sweep` (lab/__main__.py) are these plus their
command lines.

    import lab
    r = lab.run("pendulum-fuzzy-q-iteration", gamma=0.9, seed=1)
    r.converged, r.iterations, r.evaluation["return"], r.theta.shape, r.folder
    s = lab.sweep("pendulum-fuzzy-q-iteration", {"gamma": [0.9, 0.95]})
    s.rows, [r.theta.shape for r in s.results]
"""

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np


@dataclass(frozen=True)
class Result:
    """A finished run, read back from its folder (summary.json, params.npz, run.rrd): what `lab run` writes."""

    lesson: str
    folder: Path
    summary: dict = field(repr=False)
    params: dict[str, np.ndarray] = field(repr=False)

    @property
    def converged(self) -> bool:
        """The run stopped by its stopping rule (not by its iteration limit)."""
        return bool(self.summary["converged"])

    @property
    def iterations(self) -> int:
        """The iterates the run computed (episodes, for an online learner)."""
        return int(self.summary["iterations"])

    @property
    def history(self) -> list[dict]:
        """One entry per iterate: k, δ and the diagnostics (and the return where the run evaluated it)."""
        return self.summary["history"]

    @property
    def evaluation(self) -> dict:
        """The final greedy rollout's figures from the lesson's start: return, success, time to goal, …"""
        return self.summary["evaluation"]

    @property
    def theta(self) -> np.ndarray | None:
        """The last iterate's parameters (θ of a Q-function, a network's weights), if it has them."""
        return self.params.get("theta")

    @property
    def K(self) -> np.ndarray | None:
        """The last gain of an LQR-family run."""
        return self.params.get("K")

    @property
    def P(self) -> np.ndarray | None:
        """The last value matrix of an LQR-family run (the cost x' P x)."""
        return self.params.get("P")

    @property
    def recording(self) -> Path:
        """The run's Rerun recording (open it with `lab view`)."""
        return self.folder / "run.rrd"


def configure(lesson: str, settings: dict[str, Any] | None = None, seed: int | None = None):
    """(the lesson, its experiment config) with `settings` (dotted keys, as `--set`) and `seed` applied; a bad
    value raises ConfigError naming the key and what is allowed."""
    from lab.lessons import resolve

    overrides = dict(settings or {})
    if seed is not None:
        overrides["seed"] = seed
    found = resolve(lesson)
    return found, found.experiment_config(overrides)


def run(lesson: str, settings: dict[str, Any] | None = None, *, seed: int | None = None,
        out: str | Path | None = None, force: bool = False, progress: bool = False, **keys: Any) -> Result:
    """Run a lesson to its stopping rule and return its result.

    Settings are the lesson's config keys: top-level ones as keywords (`gamma=0.9`), dotted ones in `settings`
    (`{"approximator.grid": [21, 11]}`) or as keywords with `__` for the dot (`approximator__grid=[21, 11]`).
    The run is written to `out` (default runs/<time>-<lesson>), as `lab run --out` would."""
    from lab.common.files import prepare_output
    from lab.compute.executor import ExecutorJobs
    from lab.runs.runner import default_out_dir, run_lesson

    merged = {**(settings or {}), **{key.replace("__", "."): value for key, value in keys.items()}}
    found, config = configure(lesson, merged, seed)
    folder = prepare_output(Path(out) if out is not None else default_out_dir(found.id), force=force)
    jobs = ExecutorJobs()  # worker processes only for a lesson that spreads its preparation (the wheeled study)
    try:
        run_lesson(found.id, config, folder, show_progress=progress, source=tuple(found.source), jobs=jobs)
    finally:
        jobs.close()
    return load_result(folder)


@dataclass(frozen=True)
class Sweep:
    """A finished sweep's folder: one row per combination (the settings, then iterations, converged, return,
    success, time to goal, wall time, why it stopped, its folder), sweep.csv and sweep.svg beside the runs."""

    lesson: str
    folder: Path
    rows: list[dict] = field(repr=False)

    @property
    def results(self) -> list[Result]:
        """Each run that wrote its files, read back as `lab.run` returns it (in the rows' order)."""
        folders = [self.folder / row["folder"] for row in self.rows]
        return [load_result(f) for f in folders if (f / "summary.json").exists()]

    @property
    def failed(self) -> list[dict]:
        """The rows of the runs that did not run (their `stopped` says why)."""
        return [row for row in self.rows if row.get("iterations") is None]


def sweep_folder(lesson_id: str, out: str | Path | None, force: bool) -> Path:
    """The sweep's folder: `out`, or runs/<time>-<lesson>-sweep; one holding files only with `force`."""
    import time

    from lab.common.files import BadOutput
    from lab.spec.config import ConfigError

    folder = Path(out) if out is not None else Path("runs") / f"{time.strftime('%Y%m%d-%H%M%S')}-{lesson_id}-sweep"
    if folder.exists() and not folder.is_dir():
        raise BadOutput(f"--out: {folder} is a file, not a folder")
    if folder.exists() and any(folder.iterdir()) and not force:
        raise ConfigError(f"--out: {folder} already holds files; pass --force to write into it")
    return folder


def sweep(lesson: str, axes: dict[str, list], settings: dict[str, Any] | None = None, *, seed: int | None = None,
          out: str | Path | None = None, force: bool = False, workers: int | None = None, progress: bool = False,
          executor: str | None = None) -> Sweep:
    """Run every combination of the values in `axes` (config key → values, e.g. {"gamma": [0.9, 0.99]}), each
    with `settings` and `seed`, in parallel: local worker processes (`workers`, default one per core) or the Dask
    cluster at the address `executor`. Every combination is validated before any runs (ConfigError naming the
    key and the combination); the runs are written as `lab sweep --out` writes them."""
    from lab.compute.sweep import run_sweep
    from lab.lessons import resolve
    from lab.spec.config import ConfigError

    found = resolve(lesson)
    if workers is not None and workers < 1:
        raise ConfigError(f"--workers: at least 1 (got {workers})")
    folder = sweep_folder(found.id, out, force)
    base = {**(settings or {}), **({} if seed is None else {"seed": seed})}
    rows = run_sweep(found, {key: list(values) for key, values in axes.items()}, base, folder, workers,
                     show_progress=progress, executor=executor)
    return Sweep(found.id, folder, rows)


def load_result(folder: str | Path) -> Result:
    """The result of a finished run's folder (one `lab run` or `lab.run` wrote)."""
    folder = Path(folder)
    summary = json.loads((folder / "summary.json").read_text())
    with np.load(folder / "params.npz") as data:
        params = {name: data[name] for name in data.files}
    return Result(summary["lesson"], folder, summary, params)


def plant(name: str):
    """The plant registered as `name`, built with its default parameters (e.g. lab.plant("pendulum"))."""
    from lab.systems import PLANTS

    if name not in PLANTS:
        raise ValueError(f"no plant {name!r}; the plants: {', '.join(sorted(PLANTS))}")
    return PLANTS[name]()
