"""What the assignment panel's buttons do in a tab: **Check my work** runs the task's runs for the current settings
on the workers and shows its rubric's result; **Submit** writes the checked settings and the check's recording
into the submissions folder, under the name the student typed. The panel (lab/ui/panels/assignment.py) draws the
buttons; this holds the tab's last check, so that only checked settings are submitted."""

import html
from pathlib import Path

from lab.common.text import cut
from lab.ui.panels.assignment import AssignmentPanel, folder_name, result_html, write_submission


class AssignmentWork:
    """Checking and submitting one lesson's tasks in a session's tab (made anew when the tab loads a lesson)."""

    def __init__(self, session):
        self.session = session
        self.panel: AssignmentPanel | None = None
        self.checked: tuple | None = None  # (assignment id, task id, values, run folder) of the last check

    def task_values(self, task) -> tuple[dict, list[str]]:
        """The current values of the task's keys, and the keys changed from the lesson that it does not allow."""
        s = self.session
        values = {key: s.value_of(key) for key in task.allowed}
        default = s.lesson.experiment_config()
        other = [key for key in s.overrides if key not in task.allowed and key not in task.set
                 and s.value_of(key) != s.value_in(default, key)]
        return values, other

    def check(self, a, task) -> None:
        """Check my work: the task's runs for the current settings, computed in the workers, then its rubric."""
        from lab.grading.grade import check_settings, refused

        s, panel = self.session, self.panel
        values, other = self.task_values(task)
        if other:
            panel.show(result_html(refused("you", task, f"you changed {', '.join(other)}, which this task does not "
                                                        f"let you set (allowed: {', '.join(task.allowed)})")))
            return
        panel.show('<div id="assignment-result" style="font-size:12px">checking: the task\'s runs compute in the '
                   "workers…</div>")
        dirs: dict[str, Path] = {}

        def done(result) -> None:  # the executor's thread
            s.post(lambda: self._checked(a, task, values, dirs, result))

        dirs.update(check_settings(s.executor, a, task, values, s.runs_dir, done, "you", prefix=s.run_tag("check")))
        for d in dirs.values():
            s.store.begin(d)

    def _checked(self, a, task, values: dict, dirs: dict[str, Path], result) -> None:
        s = self.session
        for d in dirs.values():
            s.store.end(d)
        s.enforce_budget()
        if s.assignment is not self.panel or self.panel.current != (a, task):
            return  # another task or lesson meanwhile
        self.checked = (a.id, task.id, values, dirs.get("run"))
        self.panel.show(result_html(result))

    def submit(self, a, task) -> None:
        """Submit: the checked settings and the check's recording, into the submissions folder under the name."""
        s = self.session
        if s.submissions is None:
            return
        name = folder_name(s.student_name)
        if name is None:
            s.status.content = "⚠ Submit: type your name first (under the lesson picker): your folder's name"
            return
        values, _ = self.task_values(task)
        if self.checked is None or self.checked[:3] != (a.id, task.id, values):
            s.status.content = "⚠ Submit: check your work first (the check records the run you submit)"
            return
        run_dir = self.checked[3]
        try:
            path = write_submission(s.submissions / name, task, values, run_dir / "run.rrd" if run_dir else None)
        except OSError as err:  # a full disk, or a folder a student replaced by a link
            s.status.content = f"⚠ Submit: not written ({html.escape(cut(str(err), 200))}); ask the teacher"
            return
        s.status.content = f"submitted {task.id} for {html.escape(name)}: {html.escape(str(path))}"
