"""Headless runs: lesson config → iterate loop → recording → summary.json and params.npz."""

import json
import platform
import time
from dataclasses import dataclass, field
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

import numpy as np

from lab import __version__
from lab.algorithms.iterate import Iterate
from lab.experiment import Experiment
from lab.progress import Progress
from lab.recording import RunRecorder

PACKAGES = ("numpy", "scipy", "control", "pydantic", "mujoco", "rerun-sdk", "viser")


def versions() -> dict[str, str]:
    out = {"python": platform.python_version(), "bellman-lab": __version__}
    for name in PACKAGES:
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            out[name] = "not installed"
    return out


def snapshot_schedule(k: int) -> bool:
    """Iterates at which V, the policy and the greedy return are recorded: 1, 2, 3, 4, 6, 9, 13, ... (×1.4)."""
    if k <= 4:
        return True
    m = 4
    while m < k:
        m = int(np.ceil(m * 1.4))
    return m == k


@dataclass
class RunResult:
    summary: dict
    last: Iterate | None
    history: list[dict] = field(default_factory=list)


class Interrupted(Exception):
    """Ctrl-C during a run; carries the partial result (its files are written)."""

    def __init__(self, result: RunResult):
        super().__init__("interrupted")
        self.result = result


def default_out_dir(lesson_id: str) -> Path:
    return Path("runs") / f"{time.strftime('%Y%m%d-%H%M%S')}-{lesson_id}"


def run_lesson(lesson_id: str, config, out_dir: Path, show_progress: bool = True) -> RunResult:
    """Run the configured algorithm until it stops; write run.rrd, summary.json and params.npz into out_dir."""
    exp = Experiment(config)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    cfg = config.model_dump(mode="json")
    history: list[dict] = []
    last: Iterate | None = None
    converged = interrupted = False
    t0 = time.perf_counter()
    progress = Progress(lesson_id, enabled=show_progress)
    with RunRecorder(out_dir / "run.rrd", name=lesson_id, config=cfg, versions=versions()) as rec:
        try:
            iterates = exp.iterates()
            for it in iterates:
                last = it
                history.append({"k": it.k, "delta": it.delta, **it.diagnostics, **({"label": it.label} if it.label else {})})
                rec.log_iterate(it)
                record_snapshot(exp, rec, it, history)
                progress.update(it.k, it.delta)
                if exp.done(it):
                    converged = exp.is_control and it.delta <= config.algorithm.tol
                    break
            else:
                converged = True  # the algorithm ran to its own end (e.g. every approximator fitted)
        except KeyboardInterrupt:
            interrupted = True
        finally:
            progress.close()
        wall = time.perf_counter() - t0
        evaluation = {"return": None, "success": None, "time_to_goal_s": None,
                      "initial_state": config.evaluation.initial_state if exp.is_control else None}
        if exp.is_control and last is not None and not interrupted:
            rollout = exp.evaluate(last.theta)
            rec.log_rollout(rollout, exp.system.state_names, exp.system.input_names, exp.system.name)
            record_snapshot(exp, rec, last, history, force=True, rollout=rollout)
            evaluation.update({"return": rollout.discounted_return, "success": rollout.success,
                               "time_to_goal_s": rollout.time_to_goal_s})
        if not exp.is_control:
            evaluation["validation_mse"] = {h["label"]: h["validation_mse"] for h in history}
    summary = {
        "lesson": lesson_id,
        "algorithm": config.algorithm.name,
        "config": cfg,
        "seed": config.seed,
        "iterations": last.k if last else 0,
        "converged": bool(converged),
        "interrupted": interrupted,
        "history": history,
        "evaluation": evaluation,
        "wall_time_s": wall,
        "versions": versions(),
        "recording": str(out_dir / "run.rrd"),
    }
    (out_dir / "summary.json").write_text(json.dumps(summary, indent=2))
    save_params(exp, last, out_dir / "params.npz")
    result = RunResult(summary, last, history)
    if interrupted:
        raise Interrupted(result)
    return result


def record_snapshot(exp: Experiment, rec: RunRecorder, it: Iterate, history: list[dict],
                    force: bool = False, rollout=None) -> None:
    """V, policy and the greedy return at the scheduled iterates (and at the end)."""
    if not exp.is_control:
        rec.log_approximation(it.k, it.label, it.values, (31, 31), it.delta)
        return
    if not (force or snapshot_schedule(it.k)):
        return
    if len(exp.grid.shape) == 2:
        V, h = exp.surfaces(it.theta)
        rec.log_surfaces(it.k, V, h, exp.problem.actions)
    else:
        rec.log_table(it.k, "surfaces/Q", it.theta, ["state", "action"])
    rollout = rollout or exp.evaluate(it.theta)
    rec.log_evaluation(it.k, rollout)
    history[-1]["return"] = rollout.discounted_return


def save_params(exp: Experiment, last: Iterate | None, path: Path) -> None:
    arrays = {}
    if last is not None and last.theta is not None:
        arrays["theta"] = last.theta
    if exp.is_control:
        if hasattr(exp.basis, "centers"):
            arrays["centers"] = exp.basis.centers
        arrays["actions"] = exp.problem.actions
    elif last is not None:
        arrays["validation_points"] = exp.validation_points
    np.savez(path, **arrays)
