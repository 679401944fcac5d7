"""`lab grade`: every submission of a class folder, headless, recorded, judged by the assignment's rubric.

    SUBMISSIONS/<student>/settings.toml, NAME.py, ...   →   OUT/<student>/<task>/run/ (summary.json, params.npz,
    run.rrd), OUT/<student>/feedback.md, OUT/grades.csv, OUT/grades.json, OUT/report.html

A settings task's runs compute in the lab's executor (worker processes started once, or a Dask cluster): no
student code runs there, only validated settings. A code task runs in this process, the lab's own algorithm
with the student's function in its sandbox (lab/grading/sandbox.py), `jobs` at a time. Every run is seeded:
grading twice gives the same grades. A student whose files and assignment are unchanged since the last grading
into OUT is not graded again (OUT/<student>/grade.json holds the fingerprint).
"""

import csv
import hashlib
import json
import re
import shutil
import sys
import threading
import time
import tomllib
import traceback
from concurrent.futures import ThreadPoolExecutor
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from lab import budget
from lab.algorithms.plugins import replaced
from lab.config import ConfigError
from lab.executor import Failure, Finished, RunRequest
from lab.grading.assignment import Assignment, Task
from lab.grading.evidence import Evidence
from lab.grading.plugins import PLUGINS, WrongAnswer
from lab.grading.rubric import CHECKS, describe
from lab.grading.sandbox import Limits, Sandbox, SandboxFault, isolation
from lab.registry import estimate
from lab.runner import run_lesson, versions

COLUMNS = ("student", "task", "points", "max_points", "reason")
STUDENT = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._-]{0,79}$")


@dataclass
class Result:
    student: str
    task: str
    points: float
    max_points: float
    reason: str = ""
    folder: str | None = None  # the task's run folder, relative to OUT
    items: list[dict] = field(default_factory=list)  # per rubric item: check, asks, points, max_points, why


def students(submissions: Path) -> list[str]:
    names = sorted(p.name for p in submissions.iterdir() if p.is_dir() and not p.name.startswith("."))
    bad = [n for n in names if not STUDENT.match(n)]
    if bad:
        raise ConfigError(f"submission folder names are letters, digits, '.', '_' and '-' (got {bad[0]!r})")
    return names


def fingerprint(assignment: Assignment, folder: Path) -> str:
    h = hashlib.sha256(assignment.path.read_bytes())
    h.update(json.dumps(versions(), sort_keys=True).encode())
    for task in assignment.tasks:
        f = folder / task.file
        h.update(task.file.encode() + b"\0" + (f.read_bytes() if f.is_file() else b"<missing>") + b"\0")
    return h.hexdigest()


def _flatten(d: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out.update(_flatten(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


def settings_of(task: Task, folder: Path) -> dict:
    """The student's `--set` keys for a settings task; ConfigError with the reason when they cannot be used."""
    f = folder / task.file
    if not f.is_file():
        raise ConfigError(f"no {task.file} in the submission")
    try:
        data = tomllib.loads(f.read_text())
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as err:
        raise ConfigError(f"{task.file} is not valid TOML: {err}") from None
    if task.id not in data or not isinstance(data[task.id], dict):
        raise ConfigError(f"{task.file} has no [{task.id}] table")
    values = _flatten(data[task.id])
    extra = sorted(set(values) - set(task.allowed))
    if extra:
        raise ConfigError(f"{task.file} sets {extra[0]}, which this task does not let you set; allowed: "
                          f"{', '.join(task.allowed)}")
    return values


def score(task: Task, ev: Evidence | None, stopped: str = "") -> tuple[float, str, list[dict]]:
    """(points, reason, per item) of one task's evidence; no evidence (the run could not run): every item 0."""
    items: list[dict] = []
    for item in task.rubric:
        asks = describe(item.check, item.params)
        if ev is None:
            why: str | None = stopped
        else:
            try:
                why = CHECKS[item.check](ev, **item.params)
            except (OSError, KeyError, ValueError) as err:
                why = f"the run's files could not be checked ({type(err).__name__}: {err})"
            if why is None and stopped and item.check not in ("basis_at_most", "actions_at_most"):
                why = stopped
        items.append({"check": item.check, "asks": asks, "points": 0.0 if why else item.points,
                      "max_points": item.points, "why": why or ""})
    points = float(sum(i["points"] for i in items))
    reason = stopped if ev is None else "; ".join(f"{i['asks']}: {i['why']}" for i in items if i["why"])
    return points, reason, items


class Grader:
    def __init__(self, assignment: Assignment, submissions: Path, out: Path, jobs: int = 2,
                 executor: str | None = None, show_progress: bool = True):
        self.a, self.submissions, self.out = assignment, Path(submissions), Path(out)
        self.jobs, self.executor_address, self.show_progress = jobs, executor, show_progress
        self.lock = threading.Lock()
        self.done = 0
        self.t0 = time.perf_counter()

    # -- the whole class ------------------------------------------------------------------------------------------
    def grade(self) -> list[Result]:
        from lab.cluster import open_executor

        names = students(self.submissions)
        self.out.mkdir(parents=True, exist_ok=True)
        results: dict[str, list[Result]] = {}
        todo = []
        for name in names:
            previous = self._previous(name)
            if previous is not None:
                results[name] = previous
            else:
                todo.append(name)
        self.total, self.skipped = len(names), len(names) - len(todo)
        self._progress()
        code_tasks = [t for t in self.a.tasks if t.kind == "code"]
        references = {t.id: self._reference(t) for t in code_tasks}
        pool = open_executor(self.executor_address, self.jobs) if todo else None
        try:
            pending: dict[str, dict[str, Result | None]] = {n: {t.id: None for t in self.a.tasks} for n in todo}
            finished = threading.Semaphore(0)
            for name in todo:
                shutil.rmtree(self.out / name, ignore_errors=True)
                for task in self.a.tasks:
                    if task.kind == "settings":
                        self._submit_settings(pool, name, task, pending, finished)
            with ThreadPoolExecutor(max(1, self.jobs)) as threads:
                futures = [(name, task, threads.submit(self._code_task, name, task, references[task.id]))
                           for name in todo for task in code_tasks]
                for name, task, future in futures:
                    pending[name][task.id] = future.result()
                n_settings = sum(t.kind == "settings" for t in self.a.tasks) * len(todo)
                for _ in range(n_settings):
                    finished.acquire()
            for name in todo:
                results[name] = [pending[name][t.id] for t in self.a.tasks]
                self._save(name, results[name])
        finally:
            if pool is not None:
                pool.close()
        if self.show_progress:
            print(file=sys.stderr)
        ordered = [r for name in names for r in results[name]]
        self._write(ordered)
        return ordered

    def _progress(self, student: bool = False) -> None:
        with self.lock:
            self.done += student
            if self.show_progress:
                shown = self.done + self.skipped
                print(f"\rgrading {self.a.id}: {shown}/{self.total} submissions ({self.skipped} unchanged), "
                      f"{time.perf_counter() - self.t0:.1f} s", end="", file=sys.stderr, flush=True)

    def _previous(self, name: str) -> list[Result] | None:
        saved = self.out / name / "grade.json"
        try:
            data = json.loads(saved.read_text())
        except (OSError, ValueError):
            return None
        if data.get("fingerprint") != fingerprint(self.a, self.submissions / name):
            return None
        return [Result(**r) for r in data["results"]]

    def _save(self, name: str, results: list[Result]) -> None:
        from lab.grading.report import feedback

        folder = self.out / name
        folder.mkdir(parents=True, exist_ok=True)
        (folder / "feedback.md").write_text(feedback(self.a, name, results))
        (folder / "grade.json").write_text(json.dumps({
            "fingerprint": fingerprint(self.a, self.submissions / name),
            "results": [asdict(r) for r in results]}, indent=1))
        self._progress(student=True)

    # -- settings tasks: validated values, computed in the executor -------------------------------------------------
    def _config(self, task: Task, values: dict):
        config = self.a.lesson_of(task).experiment_config({**task.set, **values})
        e = estimate(config)
        if e.seconds > 10 * task.time_limit_s or e.bytes > task.memory_mb * 2**20:
            raise ConfigError(f"these settings would need about {budget._duration(e.seconds)} and "
                              f"{budget._bytes(e.bytes)}, beyond the task's {task.time_limit_s:g} s and "
                              f"{task.memory_mb} MB ({e.time_driver})")
        return config

    def _submit_settings(self, pool, name: str, task: Task, pending: dict, finished: threading.Semaphore) -> None:
        folder = self.out / name / task.id
        try:
            values = settings_of(task, self.submissions / name)
            configs = {"run": self._config(task, values)}
            probe = next((i for i in task.rubric if i.check == "fails_below"), None)
            if probe is not None:
                key, step = probe.params["key"], probe.params["step"]
                value = values.get(key, _get(configs["run"], key))
                configs["probe"] = self._config(task, {**values, key: round(value - step, 12)})
        except ConfigError as err:
            points, reason, items = score(task, None, str(err))
            pending[name][task.id] = Result(name, task.id, points, task.points, reason, None, items)
            finished.release()
            return
        stopped: dict[str, str] = {}
        left = [len(configs)]

        def on_event(event, which: str) -> None:
            if isinstance(event, Failure):
                stopped[which] = ("took longer than the task's time limit" if event.during == "over_time"
                                  else event.reason)
            elif isinstance(event, Finished):
                if event.summary is None and which not in stopped:
                    stopped[which] = event.error or "the run could not start"
                with self.lock:
                    left[0] -= 1
                    last = left[0] == 0
                if last:
                    try:
                        pending[name][task.id] = self._judge(name, task, configs, stopped)
                    except Exception as err:  # a bug of the lab: the class is graded all the same
                        traceback.print_exc(file=sys.stderr)
                        points, reason, items = score(task, None, f"could not be graded ({type(err).__name__}: "
                                                                  f"{err}); the grader's log has the details")
                        pending[name][task.id] = Result(name, task.id, points, task.points, reason, None, items)
                    finished.release()

        for which, config in configs.items():
            request = RunRequest(self.a.lesson_of(task).id, config, folder / which, max_run_s=task.time_limit_s,
                                 acks=False)
            pool.submit(request, lambda e, w=which: on_event(e, w))

    def _judge(self, name: str, task: Task, configs: dict, stopped: dict[str, str]) -> Result:
        folder = self.out / name / task.id
        if "run" in stopped and not (folder / "run" / "summary.json").exists():
            points, reason, items = score(task, None, stopped["run"])
            return Result(name, task.id, points, task.points, reason, None, items)
        ev = Evidence(configs["run"], folder / "run")
        if "probe" in configs:
            ev.probe = Evidence(configs["probe"], folder / "probe")
        points, reason, items = score(task, ev, stopped.get("run", ""))
        return Result(name, task.id, points, task.points, reason, str((folder / "run").relative_to(self.out)), items)

    # -- code tasks: the lab's algorithm with the student's function in its sandbox ------------------------------------
    def _reference(self, task: Task) -> Evidence:
        lesson = self.a.lesson_of(task)
        config = lesson.experiment_config(task.set)
        folder = self.out / "_reference" / task.id
        if not (folder / "summary.json").exists():
            shutil.rmtree(folder, ignore_errors=True)
            run_lesson(lesson.id, config, folder, show_progress=False)
        return Evidence(config, folder)

    def _code_task(self, name: str, task: Task, reference: Evidence) -> Result:
        plugin = PLUGINS[task.function]
        base = self.out / name / task.id
        lesson = self.a.lesson_of(task)
        config = lesson.experiment_config(task.set)
        source = self.submissions / name / task.file
        if not source.is_file():
            points, reason, items = score(task, None, f"no {task.file} in the submission")
            return Result(name, task.id, points, task.points, reason, None, items)
        limits = Limits(cpu_s=task.time_limit_s, memory_mb=task.memory_mb, wall_s=2 * task.time_limit_s + 10,
                        call_s=min(30.0, task.time_limit_s))
        cases: list[tuple[str, bool, str]] = []
        try:
            with Sandbox(base / "sandbox", source, plugin.name, plugin.params, limits) as sandbox:
                for what, args in plugin.cases():
                    cases.append((what, *_compare(sandbox.call(*args), plugin.reference(*args), task.tol)))
                with replaced({plugin.replaces: plugin.adapt(sandbox.call)}):
                    run_lesson(lesson.id, config, base / "run", show_progress=False)
        except (SandboxFault, WrongAnswer) as err:
            stopped = str(err)
        except Exception as err:  # the lab's algorithm refused what the student's function computed
            stopped = f"the run stopped: {type(err).__name__}: {err}"  # (e.g. a singular matrix from a wrong P)
        else:
            stopped = ""
        if stopped and not (base / "run" / "summary.json").exists():
            points, reason, items = score(task, None, stopped)
            return Result(name, task.id, points, task.points, reason, None, items)
        ev = Evidence(config, base / "run", cases=cases, reference=reference)
        points, reason, items = score(task, ev, stopped)
        return Result(name, task.id, points, task.points, reason, str((base / "run").relative_to(self.out)), items)

    # -- the class's files ----------------------------------------------------------------------------------------
    def _write(self, results: list[Result]) -> None:
        from lab.grading.report import report

        with open(self.out / "grades.csv", "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=COLUMNS, extrasaction="ignore")
            w.writeheader()
            for r in results:
                w.writerow(asdict(r))
        (self.out / "grades.json").write_text(json.dumps({
            "assignment": self.a.id, "lesson": self.a.lesson, "max_points": self.a.points,
            "sandbox": isolation(), "results": [asdict(r) for r in results]}, indent=1))
        (self.out / "report.html").write_text(report(self.a, results, self.out))


def _compare(got: np.ndarray, want: np.ndarray, tol: float) -> tuple[bool, str]:
    want = np.asarray(want, float)
    if got.shape != want.shape:
        return False, f"shape {got.shape}, expected {want.shape}"
    err = float(np.max(np.abs(got - want), initial=0.0))
    allowed = tol * max(1.0, float(np.max(np.abs(want), initial=0.0)))
    return (True, "") if err <= allowed else (False, f"max |error| {err:.3g} > {allowed:.3g}")


def _get(config, key: str):
    obj = config
    for part in key.split("."):
        obj = getattr(obj, part)
    return obj


def grade(assignment: Assignment, submissions: Path, out: Path, jobs: int = 2, executor: str | None = None,
          show_progress: bool = True) -> list[Result]:
    return Grader(assignment, submissions, out, jobs, executor, show_progress).grade()
