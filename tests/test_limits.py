"""The limits a teacher sets on the server (--max-run-s, --max-grid-points, --max-sessions), over real websockets."""

import subprocess
import sys
from pathlib import Path

import pytest
from browser import free_port, wait_until
from student import Student

from lab.runs.recording import read_recording
from lab.ui.app import LabApp
from lab.ui.limits import Limits


def open_tab(app):
    before = set(app.sessions)
    student = Student(app.url)
    session = wait_until(lambda: next((s for c, s in app.sessions.items() if c not in before), None),
                         what="the student's session")
    wait_until(lambda: session.run is not None, what="the default run")
    return student, session


@pytest.mark.slow
def test_a_run_over_its_computing_budget_stops_with_its_message_beside_the_control(tmp_path):
    # Q-learning's default run takes ~1.7 s of computing on this machine (compiled); the limit is 0.5 s.
    app = LabApp(port=free_port(), lesson="pendulum-q-learning", runs_dir=tmp_path, animate=False,
                 limits=Limits(max_run_s=0.5))
    student = None
    try:
        student, session = open_tab(app)
        first = session.run
        wait_until(lambda: "--max-run-s 0.5" in session.status.content, what="the default run stopped by the limit")
        wait_until(lambda: first.summary is not None, timeout=10, what="its files, written by its worker")
        assert first.stopped and first.summary["interrupted"]
        assert 1 <= first.summary["iterations"] < 1000  # stopped early, what it learned so far recorded
        assert "/diagnostics/episode_return" in read_recording(first.recording)  # closed, and readable
        student.send_value(session.controls["gamma"].handles[0], 0.97)
        wait_until(lambda: session.run is not first and session.run.stopped, what="the next run, stopped too")
        message = session.controls["gamma"].message
        wait_until(lambda: message.visible and "--max-run-s 0.5" in message.content, what="the message beside γ")
        assert "algorithm.max_iter" in message.content  # what to make smaller, from the run's cost estimate
    finally:
        if student is not None:
            student.close()
        app.stop()


def test_the_servers_grid_cap_is_below_the_lessons_and_says_whose_it_is(tmp_path):
    app = LabApp(port=free_port(), runs_dir=tmp_path, animate=False, limits=Limits(max_grid_points=1000))
    student = None
    try:
        student, session = open_tab(app)
        wait_until(lambda: session.run.stopped, what="the default run (41 × 21 = 861 points)")
        first = session.run
        student.send_value(session.controls["approximator.grid"].handles[0], 61)  # 61 × 21 = 1281 > 1000
        message = session.controls["approximator.grid"].message
        wait_until(lambda: message.visible and "--max-grid-points" in message.content, what="the refusal")
        assert "at most 1000" in message.content and session.run is first
    finally:
        if student is not None:
            student.close()
        app.stop()


def test_a_full_lab_turns_one_more_tab_away_and_takes_it_once_a_tab_closes(tmp_path):
    app = LabApp(port=free_port(), runs_dir=tmp_path, animate=False, limits=Limits(max_sessions=1))
    students = []
    try:
        students.append(open_tab(app)[0])
        students.append(Student(app.url))
        wait_until(lambda: app.turned_away == 1, what="the second tab turned away")
        assert len(app.sessions) == 1
        students[0].close()
        wait_until(lambda: not app.sessions, what="the first tab's session gone")
        students.append(open_tab(app)[0])  # room again
        assert len(app.sessions) == 1 and app.turned_away == 1
    finally:
        for s in students:
            s.close()
        app.stop()


def test_the_limit_flags_refuse_nonsense_in_one_line(tmp_path):
    for flag, value in (("--max-run-s", "0"), ("--max-sessions", "0"), ("--disk-mb", "lots")):
        r = subprocess.run([sys.executable, "server.py", flag, value, "--port", str(free_port()),
                            "--runs-dir", str(tmp_path)], capture_output=True, text=True, timeout=60,
                           cwd=Path(__file__).resolve().parent.parent)
        assert r.returncode == 2 and flag in r.stderr and "Traceback" not in r.stderr, r.stderr
