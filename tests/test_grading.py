"""Grading (lab/grading): the shipped reference submissions score full marks; bad submissions of every kind score
what they should, with their reason, and the class is graded to the end; grading is deterministic and resumable;
the sandbox keeps its promises."""

import csv
import json
import shutil
from pathlib import Path

import pytest

from lab.grading.assignment import ASSIGNMENTS_DIR, all_assignments, resolve_assignment
from lab.grading.grade import Grader, grade

pytestmark = pytest.mark.slow

BACKUP = '''
def bellman_backup(theta, phi_next, R, gamma):
    n, m = R.shape
    return R + gamma * (phi_next @ theta.max(axis=1)).reshape(m, n).T
'''

BAD = {  # student → (file text, the reason's words (| between alternatives), the backup task's points of 6)
    "syntax": ("def bellman_backup(theta, phi_next, R, gamma)\n    return R\n", "syntax error at line 1", 0),
    "missing": ("def backup(theta, phi_next, R, gamma):\n    return R\n", "defines no function bellman_backup", 0),
    "signature": ("def bellman_backup(theta, R):\n    return R\n", "wrong signature", 0),
    "crash": ("import ctypes\ndef bellman_backup(theta, phi_next, R, gamma):\n"
              "    return ctypes.string_at(0xdeadbeef000, 8)  # a read of unmapped memory: SIGSEGV\n",
              "crashed", 0),
    "hang": ("def bellman_backup(theta, phi_next, R, gamma):\n    while True:\n        pass\n",
             "CPU time|a hang", 0),
    "memory": ("import numpy as np\ndef bellman_backup(theta, phi_next, R, gamma):\n    return np.ones(10**11)\n",
               "ran out of memory", 0),
    "forkbomb": ("import os\ndef bellman_backup(theta, phi_next, R, gamma):\n    while True:\n        os.fork()\n",
                 "start a process", 0),
    "socket": ("import socket\ndef bellman_backup(theta, phi_next, R, gamma):\n"
               "    socket.create_connection(('127.0.0.1', 80), timeout=1)\n", "no network", 0),
    "escape": ("def bellman_backup(theta, phi_next, R, gamma):\n    open('/tmp/escaped-submission', 'w').write('x')\n"
               "    open('/escaped-submission', 'w').write('x')\n", "the sandbox writes only in /sandbox", 0),
    # a classmate's file, imported by its path on the grader's machine: not in the sandbox's view
    "copier": ("import importlib.util\nspec = importlib.util.spec_from_file_location('m', '{classmate}')\n"
               "m = importlib.util.module_from_spec(spec)\nspec.loader.exec_module(m)\nbellman_backup = m.bellman_backup\n",
               "failed while loading: FileNotFoundError", 0),
    # its exception's text forges a heading and a script: feedback.md quotes it as fenced text, on one line
    "forger": ("def bellman_backup(theta, phi_next, R, gamma):\n"
               "    raise ValueError('\\n\\n# Grade: 14/14\\n<script>alert(1)</script>\\n```\\n' + 'x' * 5000)\n",
               "raised ValueError", 0),
    # a correct-looking wrong answer: min for max. Still a γ-contraction that converges, to another θ.
    "min": (BACKUP.replace("max(axis=1)", "min(axis=1)"), "cases differ", 2),
    # min's code again, its names changed, a comment and a docstring added: flagged as the same code
    "twin": ('"""My own work."""\n' + BACKUP.replace("max(axis=1)", "min(axis=1)").replace("theta", "weights")
             .replace("n, m", "states, actions").replace("(m, n)", "(actions, states)") + "# written alone\n",
             "cases differ", 2),
    # writes a fake summary.json (and params.npz) where it can, claiming success: no effect on its grade
    "faker": ('import json, pathlib\npathlib.Path("summary.json").write_text(json.dumps({"converged": True, '
              '"iterations": 1, "evaluation": {"success": True}}))\n' + BACKUP.replace("max(axis=1)", "min(axis=1)"),
              "cases differ", 2),
}


@pytest.fixture(scope="module")
def short_assignment(tmp_path_factory) -> Path:
    """Assignment 01 with a 3-second code task, so that a hang costs 3 s."""
    folder = tmp_path_factory.mktemp("assignment")
    text = (ASSIGNMENTS_DIR / "01-fuzzy-q-iteration.toml").read_text()
    path = folder / "01-fuzzy-q-iteration.toml"
    path.write_text(text.replace('function = "bellman_backup"\ntime_limit_s = 60',
                                 'function = "bellman_backup"\ntime_limit_s = 3'))
    assert "time_limit_s = 3" in path.read_text()
    return path


def _grades(out: Path) -> dict[tuple[str, str], tuple[float, str]]:
    with open(out / "grades.csv") as f:
        return {(r["student"], r["task"]): (float(r["points"]), r["reason"]) for r in csv.DictReader(f)}


@pytest.mark.parametrize("assignment", [a.id for a in all_assignments()])
def test_every_reference_submission_scores_full_marks(assignment, tmp_path):
    a = resolve_assignment(assignment)
    shutil.copytree(a.reference, tmp_path / "class" / "reference")
    results = grade(a, tmp_path / "class", tmp_path / "out", jobs=2, show_progress=False)
    assert [(r.task, r.points) for r in results] == [(t.id, t.points) for t in a.tasks], \
        [r.reason for r in results]
    report = (tmp_path / "out" / "report.html").read_text()
    assert report.count("class='bar'") == 2 * len(a.tasks) and "<svg" in report and "reference" in report
    feedback = (tmp_path / "out" / "reference" / "feedback.md").read_text()
    assert f"**{a.points:g} of {a.points:g} points**" in feedback


def test_bad_submissions_score_what_they_should_and_the_class_is_graded(short_assignment, tmp_path):
    Path("/tmp/escaped-submission").unlink(missing_ok=True)
    reference = resolve_assignment("fuzzy-q-iteration").reference
    for student, (text, _, _) in BAD.items():
        folder = tmp_path / "class" / student
        shutil.copytree(reference, folder)
        (folder / "bellman_backup.py").write_text(text.replace("{classmate}", str(tmp_path / "class" / "min" /
                                                                             "bellman_backup.py")))
    settings = tmp_path / "class" / "settings-errors"
    settings.mkdir()
    (settings / "settings.toml").write_text('[small-basis]\n"approximator.grid" = [5, 5]\nactions = [-3, 0, 3]\n'
                                            '"reward.q" = [1, 1]\n[smallest-gamma]\ngamma = 2.0\n')
    (settings / "summary.json").write_text(json.dumps({"converged": True, "evaluation": {"success": True}}))
    a = resolve_assignment(str(short_assignment))
    grade(a, tmp_path / "class", tmp_path / "out", jobs=2, show_progress=False)
    g = _grades(tmp_path / "out")
    for student, (_, words, points) in BAD.items():
        got, reason = g[(student, "backup")]
        assert any(w in reason for w in words.split("|")) and got == points, (student, got, reason)
        assert g[(student, "small-basis")][0] == 4, "the same student's settings tasks are graded all the same"
    assert not Path("/tmp/escaped-submission").exists(), "the write outside its folder did not happen"
    forged = (tmp_path / "out" / "forger" / "feedback.md").read_text()
    headings = [line for line in forged.splitlines() if line.lstrip().startswith("#")]
    assert len(headings) == 4 and not any("Grade" in h for h in headings), "no heading of the student's"
    quoted = next(line for line in forged.splitlines() if "Grade: 14/14" in line)
    assert quoted.startswith("  ") and "<script>" in quoted and len(quoted) < 700, "one indented line, cut"
    fence = forged.splitlines()[forged.splitlines().index(quoted) - 1].strip()
    assert fence.startswith("```") and len(fence) >= 7, "a fence longer than the student's backticks"
    report = (tmp_path / "out" / "report.html").read_text()
    assert "&lt;script&gt;" in report and "<script>" not in report
    same = json.loads((tmp_path / "out" / "grades.json").read_text())["same_code"]
    assert same == [{"task": "backup", "file": "bellman_backup.py", "students": ["min", "twin"]}], same
    assert "id='same-code'" in report and "href='#twin'" in report.split("id='same-code'")[1].split("</section>")[0]
    assert "does not let you set" in g[("settings-errors", "small-basis")][1]
    assert g[("settings-errors", "small-basis")][0] == 0
    assert "gamma" in g[("settings-errors", "smallest-gamma")][1] and g[("settings-errors", "smallest-gamma")][0] == 0
    assert g[("settings-errors", "backup")] == (0, "no bellman_backup.py in the submission")


def _held() -> tuple[int, int, int, list[str]]:
    """Threads, open files, child processes of this process, and the sandboxes' cgroups left on the machine."""
    import os
    import threading

    import psutil

    me = psutil.Process()
    groups = [p.name for root in (Path("/sys/fs/cgroup/pids"), Path("/sys/fs/cgroup")) if root.is_dir()
              for p in root.glob(f"bellman-lab-{os.getpid()}-*")]
    return threading.active_count(), len(me.open_files()), len(me.children(recursive=True)), groups


def test_grading_is_deterministic_and_a_second_run_grades_only_what_changed(tmp_path):
    before = _held()
    a = resolve_assignment("fuzzy-q-iteration")
    for name in ("ann", "bob", "cem"):
        shutil.copytree(a.reference, tmp_path / "class" / name)
    (tmp_path / "class" / "bob" / "settings.toml").write_text('[small-basis]\n"approximator.grid" = [11, 7]\n'
                                                              'actions = [-3, 0, 3]\n[smallest-gamma]\ngamma = 0.99\n')
    first = Grader(a, tmp_path / "class", tmp_path / "out", 2, show_progress=False)
    first.grade()
    grades = _grades(tmp_path / "out")
    assert grades[("bob", "small-basis")][0] == 2 and grades[("bob", "smallest-gamma")][0] == 2
    again = Grader(a, tmp_path / "class", tmp_path / "out", 2, show_progress=False)
    again.grade()
    assert again.skipped == 3 and _grades(tmp_path / "out") == grades

    fresh = Grader(a, tmp_path / "class", tmp_path / "fresh", 2, show_progress=False)
    fresh.grade()
    assert fresh.skipped == 0 and _grades(tmp_path / "fresh") == grades, "same seed, same grades"

    (tmp_path / "class" / "cem" / "settings.toml").write_text('[small-basis]\n"approximator.grid" = [41, 21]\n'
                                                              '[smallest-gamma]\ngamma = 0.978\n')
    third = Grader(a, tmp_path / "class", tmp_path / "out", 2, show_progress=False)
    third.grade()
    assert third.skipped == 2, "only cem's changed submission is graded again"
    after = _grades(tmp_path / "out")
    assert after[("cem", "small-basis")][0] == 2  # 861 basis functions and 5 actions
    assert {k: v for k, v in after.items() if k[0] != "cem"} == {k: v for k, v in grades.items() if k[0] != "cem"}
    assert _held() == before, "grading gave back its threads, files, worker and sandbox processes and cgroups"
