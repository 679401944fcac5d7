"""The lab from Python, for notebooks and scripts: `lab.run` a lesson with some settings changed and get its
result back as an object; `lab.plant` builds a plant by name. `lab run` (lab/__main__.py) is this plus its
command line.

    import lab
    r = lab.run("pendulum-fuzzy-q-iteration", gamma=0.9, seed=1)
    r.converged, r.iterations, r.evaluation["return"], r.theta.shape, r.folder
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
        return bool(self.summary["converged"])

    @property
    def iterations(self) -> int:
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
        return self.params.get("P")

    @property
    def recording(self) -> Path:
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
    from lab.files import prepare_output
    from lab.runner import default_out_dir, run_lesson

    merged = {**(settings or {}), **{key.replace("__", "."): value for key, value in keys.items()}}
    found, config = configure(lesson, merged, seed)
    folder = prepare_output(Path(out) if out is not None else default_out_dir(found.id), force=force)
    run_lesson(found.id, config, folder, show_progress=progress, source=tuple(found.source))
    return load_result(folder)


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
