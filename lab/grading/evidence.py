"""What a recorded run shows, read back from its folder: summary.json, params.npz and run.rrd (Rerun's reader).

The grader writes these folders itself (a settings task's run computes in the lab's own workers; a code task's
run computes in the grader with only the student's function in the sandbox), so nothing here was written by a
submission. The rubric (rubric.py) judges this evidence and the config the grader ran, never numbers a
submission reports.
"""

import json
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np

from lab.runs.recording import read_recording
from lab.spec.config import ExperimentConfig
from lab.systems import PLANTS


@dataclass
class Evidence:
    config: ExperimentConfig
    folder: Path
    cases: list[tuple[str, bool, str]] = field(default_factory=list)  # a code task's fixed cases: (name, ok, why)
    probe: "Evidence | None" = None  # the run at the probed value (a "smallest value" task)
    reference: "Evidence | None" = None  # the same run with the lab's own function (a code task)

    @cached_property
    def summary(self) -> dict:
        return json.loads((self.folder / "summary.json").read_text())

    @cached_property
    def params(self) -> dict[str, np.ndarray]:
        with np.load(self.folder / "params.npz", allow_pickle=False) as f:
            return {k: f[k] for k in f.files}

    @cached_property
    def recording(self) -> dict[str, list]:
        return read_recording(self.folder / "run.rrd")

    def series(self, entity: str) -> np.ndarray:
        """A scalar series of the recording, in the order it was logged (empty if the run logged none)."""
        batches = self.recording.get(entity if entity.startswith("/") else "/" + entity, [])
        values = [v for b in batches for v in b.column("Scalars:scalars").to_pylist()]
        return np.array([v[0] if isinstance(v, list) else v for v in values], float)

    @cached_property
    def system(self):
        return PLANTS[self.config.system]()

    @cached_property
    def rollout(self) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """(t, x, u) of the last greedy rollout in the recording (states at t, inputs at t[:-1]); None if none."""
        names = self.system.state_names
        x = [self._signal(n) for n in names]
        if any(s is None for s in x):
            return None
        t = x[0][0]
        u = [self._signal(n) for n in self.system.input_names]
        u_values = np.stack([s[1] for s in u], axis=1) if all(s is not None for s in u) else np.zeros((len(t) - 1, 0))
        return t, np.stack([s[1] for s in x], axis=1), u_values

    def _signal(self, name: str) -> tuple[np.ndarray, np.ndarray] | None:
        """The last rollout's (times, values) of one signal: the recording keeps the rollout of each snapshot on
        the sim_time timeline; the last chunk logged is the final one."""
        batches = self.recording.get(f"/rollout/signals/{name}")
        if not batches:
            return None
        b = batches[-1]
        t = np.array(b.column("sim_time").cast("int64").to_pylist(), float) * 1e-9
        v = np.array([row[0] for row in b.column("Scalars:scalars").to_pylist()], float)
        return t, v
