"""A server shared by a class for a day: hostile values from the page are refused at the server, nothing leaks.

The students here are browser-less websocket clients (tests/student.py) that send exactly the
messages a page sends, or messages crafted by hand.
"""

import math
import os
import threading
import time

import pytest
from browser import free_port, wait_until
from conftest import fill
from student import Student

from lab.ui.app import LabApp

pytestmark = pytest.mark.slow


def threads(pid="self") -> int:
    return len(os.listdir(f"/proc/{pid}/task"))


def open_files(pid="self") -> int:
    return len(os.listdir(f"/proc/{pid}/fd"))


def rss_mib(pid="self") -> float:
    with open(f"/proc/{pid}/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20


def worker_use(app) -> list[tuple[int, int, float]]:
    """(threads, open files, MiB) of each of the server's worker processes."""
    return [(threads(w.process.pid), open_files(w.process.pid), rss_mib(w.process.pid)) for w in app.executor.workers]


@pytest.fixture
def app(tmp_path):
    lab = LabApp(port=free_port(), runs_dir=tmp_path / "runs", animate=False)
    yield lab
    lab.stop()


def connect(app) -> tuple[Student, object]:
    before = set(app.sessions)
    student = Student(app.url)
    session = wait_until(lambda: next((s for c, s in app.sessions.items() if c not in before), None),
                         what="the student's session")
    wait_until(lambda: session.run is not None and session.run.stopped, what="the default run to finish")
    return student, session


def control_handle(session, key: str, i: int = 0):
    return session.controls[key].handles[i]


def test_values_beyond_the_lesson_controls_are_refused_at_the_server(app):
    student, session = connect(app)
    try:
        first = session.run
        gamma = control_handle(session, "gamma")
        assert gamma.max == 0.999
        student.send_value(gamma, 0.3)  # below the slider's minimum 0.5: the widget cannot send it, a script can
        wait_until(lambda: "γ (discount)" in session.status.content, what="the refusal")
        assert "must lie in [0.5, 0.999]" in session.status.content
        time.sleep(0.5)
        assert session.run is first and session.config.gamma == 0.98 and gamma.value == 0.98  # put back
        student.send_value(gamma, 0.95)  # a good value after a refused one: accepted, nothing merged
        wait_until(lambda: session.run is not first and session.config.gamma == 0.95, what="the accepted change")
    finally:
        student.close()


@pytest.mark.parametrize("what, value", [("speed", "nan×"), ("start alpha", math.nan), ("lesson", "no-such-lesson"),
                                         ("start alpha", 1e308), ("iterations/s", "1e9")])
def test_crafted_values_are_refused_once_and_nothing_floods_the_log(app, capfd, what, value):
    student, session = connect(app)
    try:
        handles = {"speed": session.view.plant_scene.speed_box, "start alpha": session.view.plant_scene.start_sliders[0],
                   "lesson": session.picker, "iterations/s": session.speed_box}
        handle = handles[what]
        before = handle.value
        frames = session.frames
        for _ in range(5):
            student.send_value(handle, value)
        wait_until(lambda: "⚠" in session.status.content, what="the refusal in the page")
        wait_until(lambda: session.frames > frames + 20, what="a second of frames")
        assert handle.value == before
        assert session.lesson.id == "pendulum-fuzzy-q-iteration" and math.isfinite(session.view.plant_scene.speed)
        err = capfd.readouterr().err
        assert "Traceback" not in err
        assert err.count("refused") == 1, err
    finally:
        student.close()


def test_thirty_parameter_changes_give_back_their_threads_files_and_memory(app):
    student, session = connect(app)
    student.send_value(session.picker, "cleaning-robot-q-iteration")  # runs of a fraction of a second
    wait_until(lambda: session.lesson.id == "cleaning-robot-q-iteration" and session.run is not None
               and session.run.stopped, what="the robot")
    student.send_value(session.speed_box, "max")
    gamma = control_handle(session, "gamma")

    def change(value: float, what: str) -> None:
        run = session.run
        student.send_value(gamma, value)
        wait_until(lambda: session.run is not run and session.run.stopped, timeout=60, what=what)

    for value in (0.95, 0.96, 0.97, 0.98, 0.99):  # warm up (viser's callback pool grows to what it needs)
        change(value, "a warm-up run")
    t0, f0, m0 = threads(), open_files(), rss_mib()
    w0 = worker_use(app)
    for j in range(30):
        change(0.9 + 0.001 * j, f"change {j}")
    assert session.runs_started >= 36
    # A leak of even one thread or file per run would show as +30; the margin is for viser's own pools.
    assert threads() <= t0 + 4 and open_files() <= f0 + 4, (threads(), t0, open_files(), f0)
    assert rss_mib() < m0 + 60, (rss_mib(), m0)
    student.close()
    assert session.closed.wait(30), "the session's thread ends when its tab closes"
    assert app.executor.runs == 0, "a closed tab leaves no run in any worker"

    def workers_back() -> bool:  # a recording's writer threads end a moment after it is closed
        return all(t1 <= t + 1 and f1 <= f + 2 and m1 < m + 60 for (t, f, m), (t1, f1, m1) in zip(w0, worker_use(app)))

    wait_until(workers_back, timeout=10, what=f"the workers' threads, files and memory back to {w0}")
    unfinished = [sorted(p.name for p in run.iterdir()) for run in app.runs_dir.glob("tab*/*")
                  if sorted(p.name for p in run.iterdir()) != ["params.npz", "run.rrd", "summary.json"]]
    assert not unfinished, f"every run folder holds a finished run: {unfinished}"


def test_fifty_headless_runs_in_one_process_leave_threads_and_files_flat(tmp_path):
    from lab.lessons import resolve
    from lab.runs.runner import run_lesson

    short = {  # one lesson of each recording layout and timeline, each run a fraction of a second
        "pendulum-fuzzy-q-iteration": {"algorithm.max_iter": 3, "evaluation.duration_s": 0.2},
        "aircraft-riccati": {"algorithm.max_iter": 3},
        "pendulum-q-learning": {"algorithm.max_iter": 3, "online.episode_s": 0.5},
        "acrobot-reward-design": {"algorithm.name": "energy_swing_up", "evaluation.duration_s": 1.0},
        "rosenbrock-approximation": {"algorithm.compare": ["tabular", "rbf"]},
        "double-integrator-mpc-vs-lqr": {"mpc.steps": 3},  # OSQP solvers
        "oscillating-masses-rl-mpc": {"rl_mpc.iterations": 1, "rl_mpc.episodes": 3, "rl_mpc.trials": 2,
                                      "rl_mpc.episode_steps": 5},
        "pendulum-nmpc-swing-up": {"nmpc.duration_s": 0.15},  # CasADi's problem and IPOPT, built each run
        "pid-tuning": {"pid.duration_s": 0.5},  # python-control
    }
    configs = [(name, resolve(name).experiment_config(o)) for name, o in short.items()]
    for name, config in configs:  # warm up each layout
        run_lesson(name, config, tmp_path / f"warm-{name}", show_progress=False)
    t0, f0, m0 = threads(), open_files(), rss_mib()
    for j in range(50):
        name, config = configs[j % len(configs)]
        run_lesson(name, config, tmp_path / f"{j}-{name}", show_progress=False)
    assert threads() == t0 and open_files() == f0, (threads(), t0, open_files(), f0)
    assert rss_mib() < m0 + 60, (rss_mib(), m0)
    assert not list(tmp_path.rglob("*.part"))
    assert threading.active_count() < 10


def test_a_full_runs_folder_is_reported_beside_the_control_and_the_server_goes_on(small_disk):
    lab = LabApp(port=free_port(), runs_dir=small_disk / "runs", animate=False)
    student = None
    try:
        student, session = connect(lab)
        first = session.run
        ballast = fill(small_disk, leave=8 << 20)
        student.send_value(control_handle(session, "gamma"), 0.95)
        wait_until(lambda: "MiB free" in session.status.content, what="the full disk reported")
        message = session.controls["gamma"].message
        assert message.visible and "MiB free" in message.content and session.run is first
        ballast.unlink()
        student.send_value(control_handle(session, "gamma"), 0.96)
        wait_until(lambda: session.run is not first and session.config.gamma == 0.96, what="a run once there is room")
        assert not [p for p in (small_disk / "runs").glob("tab*/*") if not any(p.iterdir())], "no empty run folders"
    finally:
        if student is not None:
            student.close()
        lab.stop()
