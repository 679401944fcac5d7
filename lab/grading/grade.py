"""`lab grade`: every submission of a class folder, headless, recorded, judged by the assignment's rubric.

    SUBMISSIONS/<student>/settings.toml, NAME.py, ...   →   OUT/<student>/<task>/run/ (summary.json, params.npz,
    run.rrd), OUT/<student>/feedback.md, OUT/grades.csv, OUT/grades.json, OUT/report.html

Everything computes in the lab's executor (`jobs` worker processes started once with the lab imported, or a
Dask cluster: `--executor`). A settings task's runs are runs like the page's: validated settings, no student
code. A code task is a job (`code_task`): in a worker, the lab's own algorithm runs with the student's function,
each call of it in the student's sandbox (lab/grading/sandbox.py), started by that worker. Every run is seeded:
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
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from lab.algorithms.plugins import replaced
from lab.compute.executor import Failure, Finished, JobDone, RunRequest
from lab.grading import handed_in
from lab.grading.assignment import Assignment, Task
from lab.grading.confined import said
from lab.grading.copies import same_code
from lab.grading.evidence import Evidence
from lab.grading.handed_in import NotHandedIn
from lab.grading.plugins import PLUGINS, WrongAnswer
from lab.grading.rubric import CHECKS, describe
from lab.grading.sandbox import Limits, Sandbox, SandboxFault, isolation
from lab.runs.runner import run_lesson, versions
from lab.spec import budget
from lab.spec.config import ConfigError
from lab.spec.registry import estimate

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
    """The student folders of `submissions` (hidden ones aside), sorted; a name that is not letters, digits, '.', '_'
    and '-' is refused."""
    names = sorted(p.name for p in submissions.iterdir() if p.is_dir() and not p.name.startswith("."))
    bad = [n for n in names if not STUDENT.match(n)]
    if bad:
        raise ConfigError(f"submission folder names are letters, digits, '.', '_' and '-' (got {bad[0]!r})")
    return names


def fingerprint(assignment: Assignment, submissions: Path, student: str) -> str:
    """What a student's grade depends on, hashed: the assignment's file, the lab's versions and each task's handed-in
    file (or why it is missing). A regrade skips a student whose fingerprint has not changed."""
    h = hashlib.sha256(assignment.path.read_bytes())
    h.update(json.dumps(versions(), sort_keys=True).encode())
    for task in assignment.tasks:
        try:
            data = handed_in.read(submissions, student, task.file)
        except NotHandedIn as err:
            data = f"<{err}>".encode()
        h.update(task.file.encode() + b"\0" + data + b"\0")
    return h.hexdigest()


def _flatten(d: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out.update(_flatten(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


def settings_of(task: Task, submissions: Path, student: str) -> dict:
    """The student's `--set` keys for a settings task; ConfigError with the reason when they cannot be used."""
    try:
        data = tomllib.loads(handed_in.read(submissions, student, task.file).decode())
    except NotHandedIn as err:
        raise ConfigError(str(err)) from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError, RecursionError) as err:
        raise ConfigError(f"{task.file} is not valid TOML: {said(err)}") from None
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


def refused(student: str, task: Task, reason: str) -> Result:
    """The task could not run (bad settings, no file): every item 0, with the reason."""
    points, reason, items = score(task, None, reason)
    return Result(student, task.id, points, task.points, reason, None, items)


def task_config(assignment: Assignment, task: Task, values: dict):
    """The config a settings task runs for the student's values; ConfigError if it cannot run within the task's
    limits (estimated before it starts, lab/spec/budget.py)."""
    config = assignment.lesson_of(task).experiment_config({**task.set, **values})
    e = estimate(config)
    if e.seconds > 10 * task.time_limit_s or e.bytes > task.memory_mb * 2**20:
        raise ConfigError(f"these settings would need about {budget._duration(e.seconds)} and "
                          f"{budget._bytes(e.bytes)}, beyond the task's {task.time_limit_s:g} s and "
                          f"{task.memory_mb} MB ({e.time_driver})")
    return config


def check_settings(pool, assignment: Assignment, task: Task, values: dict, folder: Path,
                   done: Callable[[Result], None], student: str = "", base: Path | None = None,
                   prefix: str = "", gate: threading.Semaphore | None = None) -> dict[str, Path]:
    """Grade a settings task for `values`: its run (and the probe run of a "smallest value" check) computed by
    `pool` (an executor) into `folder`/`prefix`run (and …probe), then `done(result)` on the executor's thread.
    The grader and the page's *Check my work* both call it, so the page's points are the grader's. Returns the
    run folders it started (none when the settings are refused: then `done` has been called already). `gate`
    bounds the runs in flight (acquired before each submit, released as each run finishes): a class's hundreds of
    runs wait here, not as open recordings in the workers."""
    try:
        configs = {"run": task_config(assignment, task, values)}
        probe = next((i for i in task.rubric if i.check == "fails_below"), None)
        if probe is not None:
            key, step = probe.params["key"], probe.params["step"]
            value = values.get(key, configs["run"].value(key))
            configs["probe"] = task_config(assignment, task, {**values, key: round(value - step, 12)})
    except ConfigError as err:
        done(refused(student, task, str(err)))
        return {}
    dirs = {which: folder / f"{prefix}{which}" for which in configs}
    stopped: dict[str, str] = {}
    left = [len(configs)]
    lock = threading.Lock()

    def judge() -> Result:
        if "run" in stopped and not (dirs["run"] / "summary.json").exists():
            return refused(student, task, stopped["run"])
        ev = Evidence(configs["run"], dirs["run"])
        if "probe" in configs:
            ev.probe = Evidence(configs["probe"], dirs["probe"])
        points, reason, items = score(task, ev, stopped.get("run", ""))
        shown = str(dirs["run"].relative_to(base)) if base is not None else str(dirs["run"])
        return Result(student, task.id, points, task.points, reason, shown, items)

    def on_event(event, which: str) -> None:
        if isinstance(event, Failure):
            stopped[which] = "took longer than the task's time limit" if event.during == "over_time" else event.reason
        elif isinstance(event, Finished):
            if gate is not None:
                gate.release()
            if event.summary is None and which not in stopped:
                stopped[which] = event.error or "the run could not start"
            with lock:
                left[0] -= 1
                last = left[0] == 0
            if last:
                try:
                    result = judge()
                except Exception as err:  # a bug of the lab: the class is graded all the same
                    traceback.print_exc(file=sys.stderr)
                    result = refused(student, task, f"could not be graded ({type(err).__name__}: {err}); the "
                                                    "grader's log has the details")
                done(result)

    for which, config in configs.items():
        request = RunRequest(assignment.lesson_of(task).id, config, dirs[which], max_run_s=task.time_limit_s,
                             acks=False)
        if gate is not None:
            gate.acquire()
        pool.submit(request, lambda e, w=which: on_event(e, w))
    return dirs


class Grader:
    """Grades a class: each student's tasks on an executor's workers (student code in the sandbox), the results written
    per student and for the class (feedback.md, grades.json, report.html), progress on stderr."""
    def __init__(self, assignment: Assignment, submissions: Path, out: Path, jobs: int = 2,
                 executor: str | None = None, show_progress: bool = True):
        self.a, self.submissions, self.out = assignment, Path(submissions), Path(out)
        self.jobs, self.executor_address, self.show_progress = jobs, executor, show_progress
        self.lock = threading.Lock()
        self.done = 0
        self.t0 = time.perf_counter()

    # -- the whole class ------------------------------------------------------------------------------------------
    def grade(self) -> list[Result]:
        """Grade every student whose submission changed since the last grading (the others keep their results) and
        write the class's grades and report; the results per student, in order."""
        from lab.compute.cluster import open_executor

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
        pending: dict[str, dict[str, Result | None]] = {n: {t.id: None for t in self.a.tasks} for n in todo}
        each_done = threading.Semaphore(0)

        def task_done(name: str, task_id: str, result: Result) -> None:  # any thread
            with self.lock:
                pending[name][task_id] = result
                complete = all(r is not None for r in pending[name].values())
            if complete:  # the student's feedback is written as soon as their last task is graded
                results[name] = [r for r in pending[name].values() if r is not None]
                self._save(name, results[name])
            each_done.release()

        try:
            for name in todo:
                shutil.rmtree(self.out / name, ignore_errors=True)
            for name in todo:
                for task in code_tasks:
                    self._submit_code(pool, name, task, references[task.id], task_done)
            gate = threading.Semaphore(2 * pool.size) if pool is not None else None  # runs in flight
            for name in todo:
                for task in self.a.tasks:
                    if task.kind == "settings":
                        self._submit_settings(pool, name, task, task_done, gate)
            for _ in range(len(todo) * len(self.a.tasks)):
                each_done.acquire()
        finally:
            if pool is not None:
                pool.close()
        if self.show_progress:
            print(file=sys.stderr)
        ordered = [r for name in names for r in results[name]]
        self.copies = same_code(self.submissions, names, [(t.id, t.file) for t in code_tasks])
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
        if data.get("fingerprint") != fingerprint(self.a, self.submissions, name):
            return None
        return [Result(**r) for r in data["results"]]

    def _save(self, name: str, results: list[Result]) -> None:
        from lab.grading.report import SECTION, feedback, student_section

        folder = self.out / name
        folder.mkdir(parents=True, exist_ok=True)
        (folder / "feedback.md").write_text(feedback(self.a, name, results))
        (folder / SECTION).write_text(student_section(name, results, self.out))  # while the workers compute
        (folder / "grade.json").write_text(json.dumps({
            "fingerprint": fingerprint(self.a, self.submissions, name),
            "results": [asdict(r) for r in results]}, indent=1))
        self._progress(student=True)

    # -- settings tasks: validated values, computed in the executor -------------------------------------------------
    def _submit_settings(self, pool, name: str, task: Task, task_done: Callable, gate: threading.Semaphore) -> None:
        try:
            values = settings_of(task, self.submissions, name)
        except ConfigError as err:
            task_done(name, task.id, refused(name, task, str(err)))
            return
        check_settings(pool, self.a, task, values, self.out / name / task.id,
                       lambda result: task_done(name, task.id, result), name, self.out, gate=gate)

    # -- code tasks: the lab's algorithm with the student's function in its sandbox ------------------------------------
    def _reference(self, task: Task) -> Path:
        """The reference implementation's run of a code task (once per OUT): what the student's run is compared with.
        The lab's function is plugged in as the student's will be, so that both runs take the same path (the
        readable loop, not a compiled copy: lab/compiled) and differ only by the function."""
        lesson = self.a.lesson_of(task)
        folder = self.out / "_reference" / task.id
        if not (folder / "summary.json").exists():
            shutil.rmtree(folder, ignore_errors=True)
            replaces = PLUGINS[task.function].replaces
            with replaced({replaces: replaces.reference}):  # type: ignore[attr-defined]
                run_lesson(lesson.id, lesson.experiment_config(task.set), folder, show_progress=False)
        return folder

    def _submit_code(self, pool, name: str, task: Task, reference: Path, task_done: Callable) -> None:
        def done(event: JobDone) -> None:
            if event.error is not None:  # a bug of the lab, or the worker died: the class is graded all the same
                result = refused(name, task, f"could not be graded ({event.error})")
            else:
                result = event.result
            task_done(name, task.id, result)

        pool.call(code_task, (self.a, name, task.id, self.submissions, self.out, reference), done)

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
            "sandbox": isolation(), "same_code": self.copies, "results": [asdict(r) for r in results]}, indent=1))
        (self.out / "report.html").write_text(report(self.a, results, self.out, self.copies))


def code_task(assignment: Assignment, name: str, task_id: str, submissions: Path, out: Path,
              reference: Path) -> Result:
    """Grade one student's code task, in a worker of the executor (a job: lab.compute.executor.Executor.call): the cases
    against the reference function, then the lesson run with the student's function plugged in, each call of it
    in the student's sandbox (lab/grading/sandbox.py), and the rubric on what that run recorded."""
    task = next(t for t in assignment.tasks if t.id == task_id)
    plugin = PLUGINS[task.function]
    base = out / name / task.id
    lesson = assignment.lesson_of(task)
    config = lesson.experiment_config(task.set)
    try:
        source = handed_in.read(submissions, name, task.file)
    except NotHandedIn as err:
        return refused(name, task, str(err))
    limits = Limits(cpu_s=task.time_limit_s, memory_mb=task.memory_mb, wall_s=2 * task.time_limit_s + 10,
                    call_s=min(30.0, task.time_limit_s))
    cases: list[tuple[str, bool, str]] = []
    try:
        with Sandbox(base / "sandbox", Path(task.file).name, source, plugin.name, plugin.params, limits) as sandbox:
            for what, args in plugin.cases():
                cases.append((what, *_compare(sandbox.call(*args), plugin.reference(*args), task.tol)))
            with replaced({plugin.replaces: plugin.adapt(sandbox.call)}):
                run_lesson(lesson.id, config, base / "run", show_progress=False)
    except (SandboxFault, WrongAnswer) as err:
        stopped = str(err)
    except Exception as err:  # the lab's algorithm refused what the student's function computed
        stopped = f"the run stopped: {type(err).__name__}: {said(err)}"  # (e.g. a singular matrix from a wrong P)
    else:
        stopped = ""
    if stopped and not (base / "run" / "summary.json").exists():
        return refused(name, task, stopped)
    ev = Evidence(config, base / "run", cases=cases,
                  reference=Evidence(lesson.experiment_config(task.set), reference))
    points, reason, items = score(task, ev, stopped)
    return Result(name, task.id, points, task.points, reason, str((base / "run").relative_to(out)), items)


def _compare(got: np.ndarray, want: np.ndarray, tol: float) -> tuple[bool, str]:
    want = np.asarray(want, float)
    if got.shape != want.shape:
        return False, f"shape {got.shape}, expected {want.shape}"
    err = float(np.max(np.abs(got - want), initial=0.0))
    allowed = tol * max(1.0, float(np.max(np.abs(want), initial=0.0)))
    return (True, "") if err <= allowed else (False, f"max |error| {err:.3g} > {allowed:.3g}")



def grade(assignment: Assignment, submissions: Path, out: Path, jobs: int = 2, executor: str | None = None,
          show_progress: bool = True) -> list[Result]:
    """Grade the class in `submissions` into `out` (see Grader): `jobs` local workers, or the Dask cluster at the
    address `executor`."""
    return Grader(assignment, submissions, out, jobs, executor, show_progress).grade()
