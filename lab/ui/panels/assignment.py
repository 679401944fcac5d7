"""The assignments' settings tasks on the lesson in the page: *Check my work* grades the learner's current
settings as `lab grade` would (lab/grading/grade.py: `check_settings`, the same runs and rubric), and *Submit*
writes them, with the check's recording, into the teacher's submissions folder (`server.py --submissions DIR`).

A code task cannot be done in the page: the panel names the file to hand in.
"""

import html
import json
import os
import stat
import tomllib
from collections.abc import Callable
from functools import cache
from pathlib import Path

from lab.common.files import write_atomic
from lab.grading import handed_in
from lab.grading.assignment import Assignment, Task, all_assignments
from lab.grading.grade import STUDENT, Result

ORDER = 25  # between Parameters and View


@cache
def tasks_of(lesson_id: str) -> tuple[tuple[Assignment, Task], ...]:
    """Every task of the shipped assignments whose runs are of this lesson (read once per process)."""
    return tuple((a, t) for a in all_assignments() for t in a.tasks if a.lesson_of(t).id == lesson_id)


def label(a: Assignment, t: Task) -> str:
    return f"{a.number:02d} {a.id}: {t.id}"


def task_html(a: Assignment, t: Task) -> str:
    from lab.grading.rubric import describe

    items = "".join(f"<li>{html.escape(describe(i.check, i.params))} ({i.points:g})</li>" for i in t.rubric)
    if t.kind == "code":
        how = (f"A code task: write <code>{html.escape(t.function or '')}</code> in <code>{html.escape(t.file)}"
               "</code> and hand it in with your folder; <code>lab grade</code> checks it in its sandbox.")
    else:
        how = f"Set {', '.join(f'<code>{html.escape(k)}</code>' for k in t.allowed)}, then check your work."
    return (f'<div id="assignment-task" style="font-size:12px"><b>{html.escape(t.title)}</b> '
            f"({t.points:g} points)<ul style='margin:2px 0 2px 16px;padding:0'>{items}</ul>{how}</div>")


def result_html(r: Result) -> str:
    rows = "".join(f"<li style='color:{'#2e7d32' if not i['why'] else '#b23b2a'}'>{'✓' if not i['why'] else '✗'} "
                   f"{html.escape(i['asks'])} ({i['points']:g}/{i['max_points']:g})"
                   f"{' — ' + html.escape(i['why']) if i['why'] else ''}</li>" for i in r.items)
    return (f'<div id="assignment-result" style="font-size:12px"><b>{r.points:g} of {r.max_points:g} points'
            f"</b><ul style='margin:2px 0 2px 16px;padding:0'>{rows}</ul></div>")


def folder_name(name: str) -> str | None:
    """The submission folder of the name a learner typed (spaces become '-'); None if it cannot be one."""
    folder = "-".join(name.split())
    return folder if STUDENT.match(folder) else None


def toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, (int, float)):
        return repr(float(v)) if isinstance(v, float) else str(v)
    return json.dumps(str(v))


def write_submission(folder: Path, task: Task, values: dict, recording: Path | None) -> Path:
    """Add the task's table to folder/settings.toml (the other tasks' tables kept) and its recording beside.

    Students may write in the class folder too: nothing there is followed or written through. The student's
    folder must be a real folder (not a link), the settings are read without following a link
    (lab/grading/handed_in.py), and each file is written to a fresh temporary name (O_EXCL) and renamed over
    its place, which replaces a planted link instead of writing where it points."""
    folder.mkdir(parents=True, exist_ok=True)
    if not stat.S_ISDIR(os.lstat(folder).st_mode):
        raise OSError(f"{folder} is not a folder (a link?): not written")
    path = folder / task.file
    try:
        tables = tomllib.loads(handed_in.read(folder.parent, folder.name, task.file).decode())
    except handed_in.NotHandedIn:
        tables = {}
    except (tomllib.TOMLDecodeError, UnicodeDecodeError, RecursionError):
        tables = {}  # a settings file that is not TOML is replaced
    tables[task.id] = values
    text = "".join(f"[{tid}]\n" + "".join(f'"{k}" = {toml_value(v)}\n' for k, v in table.items()) + "\n"
                   for tid, table in tables.items())
    if recording is not None and recording.exists():  # first: settings.toml is what says a task was handed in
        write_atomic(folder / f"{task.id}.rrd", recording.read_bytes())
    write_atomic(path, text.encode())
    return path


class AssignmentPanel:
    """Built by the session when its lesson has tasks; calls back on the session's thread through `post`."""

    def __init__(self, gui, tasks, can_submit: bool, guard,
                 on_check: Callable[[Assignment, Task], None], on_submit: Callable[[Assignment, Task], None]):
        self.tasks = {label(a, t): (a, t) for a, t in tasks}
        self.folder = gui.add_folder("Assignment", order=ORDER)
        with self.folder:
            first = next(iter(self.tasks))
            self.picker = gui.add_dropdown("task", options=list(self.tasks), initial_value=first,
                                           hint="a task of the course's assignments on this lesson")
            self.text = gui.add_html(task_html(*self.tasks[first]))
            self.check = gui.add_button("Check my work", hint="grade the current settings as the teacher's "
                                        "`lab grade` will: the same runs, the same rubric")
            self.submit = gui.add_button("Submit", disabled=not can_submit,
                                         hint="write these settings and the check's recording into the class's "
                                              "submissions folder, under your name" if can_submit else
                                              "the server was started without --submissions DIR")
            self.why_not = gui.add_html("")  # why Check or Submit is greyed out, in words under them
            self.result = gui.add_html("")
        self.on_check, self.on_submit, self.can_submit = on_check, on_submit, can_submit
        guard.on_update(self.picker, lambda e: self._picked(e.target.value))
        guard.on_update(self.check, lambda _: self.on_check(*self.current))
        guard.on_update(self.submit, lambda _: self.on_submit(*self.current))
        self._picked(first)

    @property
    def current(self) -> tuple[Assignment, Task]:
        return self.tasks[self.picker.value]

    def _picked(self, value: str) -> None:
        if value not in self.tasks:
            return
        a, t = self.tasks[value]
        self.text.content = task_html(a, t)
        self.result.content = ""
        self.check.disabled = t.kind != "settings"
        self.submit.disabled = not self.can_submit or t.kind != "settings"
        why = ("this task hands in code: write its file in your folder and the teacher grades it with lab grade"
               if t.kind != "settings" else
               "Submit is off: this server was started without a submissions folder (server.py --submissions "
               "DIR); Check my work still grades your settings" if not self.can_submit else "")
        self.why_not.content = f'<div id="assignment-why-not" style="font-size:12px;color:#555">{why}</div>' if why else ""

    def show(self, text: str) -> None:
        self.result.content = text

    def remove(self) -> None:
        self.folder.remove()
