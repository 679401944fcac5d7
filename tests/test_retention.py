"""The disk budget of the server's recordings: per tab and in all, the oldest unkept finished runs go first; a run
that is kept or still shown never goes. The page's "keep this run" toggle, over a real websocket."""

import os
import time

import pytest

from lab.ui.retention import KEPT, MB, RunStore


def make_run(root, session: str, name: str, size: int, age_s: float):
    run = root / session / name
    run.mkdir(parents=True)
    (run / "run.rrd").write_bytes(b"x" * size)
    stamp = time.time() - age_s
    os.utime(run / "run.rrd", (stamp, stamp))
    return run


def test_the_oldest_unkept_runs_of_a_tab_over_its_budget_are_deleted(tmp_path):
    store = RunStore(tmp_path, session_bytes=2500, total_bytes=100_000)
    old, kept, shown, new = (make_run(tmp_path, "tab1", n, 1000, age) for n, age in
                             (("a", 40), ("b", 30), ("c", 20), ("d", 10)))
    other = make_run(tmp_path, "tab2", "e", 1000, 50)  # another tab within its own budget: untouched
    store.keep(kept, True)
    store.begin(shown)
    deleted = store.enforce()  # tab1 holds 4 kB > 2.5: "a" goes (oldest), "b" is kept, "c" is shown, so "d"
    assert deleted == [old, new] and not old.exists() and not new.exists()
    assert kept.exists() and shown.exists() and other.exists()
    assert (kept / KEPT).exists() and store.usage().kept == 1
    store.end(shown)
    assert store.enforce() == []  # b and c: 2 kB (and the marker), within the tab's budget
    store.keep(kept, False)
    store.end(make_run(tmp_path, "tab1", "f", 1000, 0))  # a new run joins the budget when its files are written
    assert store.enforce() == [kept]  # 3 kB: the oldest is b, no longer kept


def test_the_total_budget_deletes_across_tabs_oldest_first_and_never_a_kept_run(tmp_path):
    store = RunStore(tmp_path, session_bytes=100_000, total_bytes=2500)
    a = make_run(tmp_path, "tab1", "a", 1000, 40)
    b = make_run(tmp_path, "tab2", "b", 1000, 30)
    c = make_run(tmp_path, "tab1", "c", 1000, 20)
    d = make_run(tmp_path, "tab2", "d", 1000, 10)
    store.keep(a, True)
    assert store.enforce() == [b, c]  # 4 kB > 2.5: a is kept, so b then c (a and d left)
    assert a.exists() and d.exists()
    store.keep(a, False)
    assert store.enforce() == []  # 2 kB: within budget
    assert str(store.usage()) == f"{2000 / MB:.1f} MB in 2 runs (0 kept)"


def test_only_run_folders_two_levels_down_are_ever_touched(tmp_path):
    store = RunStore(tmp_path, session_bytes=0, total_bytes=0)
    notes = tmp_path / "tab1" / "notes"
    notes.mkdir(parents=True)
    (notes / "mine.txt").write_text("a teacher's file")  # not a run: no run.rrd, no summary.json
    (tmp_path / "README").write_text("not a tab")
    run = make_run(tmp_path, "tab1", "r", 10, 5)
    assert store.enforce() == [run]
    assert (notes / "mine.txt").exists() and (tmp_path / "README").exists()


@pytest.mark.slow
def test_a_tab_over_its_budget_keeps_the_run_it_shows_and_the_one_it_kept(tmp_path):
    from browser import free_port, wait_until
    from student import Student

    from lab.ui.app import LabApp
    from lab.ui.limits import Limits

    app = LabApp(port=free_port(), runs_dir=tmp_path / "runs", animate=False,
                 limits=Limits(session_disk_mb=0.001))  # ≈ 1 kB
    student = None
    try:
        before = set(app.sessions)
        student = Student(app.url)
        session = wait_until(lambda: next((s for c, s in app.sessions.items() if c not in before), None),
                             what="the student's session")
        wait_until(lambda: session.run is not None and session.run.stopped, what="the default run")
        first = session.run
        student.send_value(session.keep_box, True)
        wait_until(lambda: (first.out_dir / KEPT).exists(), what="the kept marker")
        gamma = session.controls["gamma"].handles[0]
        runs = [first]
        for value in (0.95, 0.96, 0.97):
            student.send_value(gamma, value)
            wait_until(lambda v=value: session.run is not runs[-1] and session.config.gamma == v
                       and session.run.stopped, what=f"the run with γ = {value}")
            runs.append(session.run)
        assert session.keep_box.value is False  # a new run starts unkept
        wait_until(lambda: not runs[1].out_dir.exists() and not runs[2].out_dir.exists(), what="the unkept ones gone")
        assert first.out_dir.exists() and (first.out_dir / "run.rrd").exists()  # kept
        wait_until(lambda: (runs[3].out_dir / "summary.json").exists(), what="the shown run's summary")
        assert runs[3].out_dir.exists() and (runs[3].out_dir / "run.rrd").exists()  # shown
        assert runs[3].out_dir.parent == app.runs_dir / f"tab{session.client.client_id}"
    finally:
        if student is not None:
            student.close()
        app.stop()
