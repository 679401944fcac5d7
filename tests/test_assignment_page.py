"""An assignment in the page (real browser): *Check my work* gives the reference settings the grader's full marks
and a wrong setting its reason; *Submit* writes the folder that `lab grade` then grades the same."""

import shutil
import tomllib

import pytest
from browser import free_port, readout, text_box, type_into, wait_until

from lab.grading.assignment import resolve_assignment
from lab.grading.grade import grade
from lab.ui.app import LabApp
from lab.ui.classroom import Preset

pytestmark = [pytest.mark.browser, pytest.mark.slow]


def _result(page) -> str:
    box = page.locator("#assignment-result")
    return box.inner_text() if box.count() else ""


def test_check_my_work_and_submit(browser, tmp_path):
    app = LabApp(port=free_port(), runs_dir=tmp_path / "runs", animate=False, submissions=tmp_path / "class")
    context = browser.new_context(viewport={"width": 1400, "height": 1000})
    try:
        page = context.new_page()
        page.goto(app.url)
        wait_until(lambda: readout(page, "state") == "converged", what="the first run")
        session = next(iter(app.sessions.values()))
        type_into(text_box(page, "your name"), "Ada Lovelace")
        wait_until(lambda: session.student_name == "Ada Lovelace", what="the name at the server")
        reference = tomllib.loads((resolve_assignment("fuzzy-q-iteration").reference / "settings.toml").read_text())

        lesson = "pendulum-fuzzy-q-iteration"
        session.post(lambda: session.apply_preset(Preset(lesson, {"approximator.grid": [5, 5], "actions": [-3, 0, 3]})))
        wait_until(lambda: session.run is not None and session.run.config.approximator.grid == [5, 5]
                   and session.run.stopped, what="the 5 × 5 run")
        page.get_by_role("button", name="Check my work").click()
        wait_until(lambda: "of 4 points" in _result(page), timeout=120, what="the check of a 5 × 5 grid")
        text = _result(page)
        assert text.startswith("2 of 4 points") and "ends outside the goal region" in text, text

        session.post(lambda: session.apply_preset(Preset(lesson, reference["small-basis"])))
        wait_until(lambda: session.run is not None and session.run.config.approximator.grid == [23, 13]
                   and session.run.stopped, what="the reference's run")
        page.get_by_role("button", name="Check my work").click()
        wait_until(lambda: _result(page).startswith("4 of 4 points"), timeout=120, what="full marks")
        page.screenshot(path=str(tmp_path / "assignment.png"))
        shutil.copyfile(tmp_path / "assignment.png", "/tmp/assignment-panel.png")

        page.get_by_role("button", name="Submit").click()
        folder = tmp_path / "class" / "Ada-Lovelace"
        wait_until(lambda: (folder / "settings.toml").exists(), what="the submission")
        assert (folder / "small-basis.rrd").stat().st_size > 0
        submitted = tomllib.loads((folder / "settings.toml").read_text())
        assert submitted["small-basis"]["approximator.grid"] == [23, 13]
        assert submitted["small-basis"]["actions"] == [-3.0, 0.0, 3.0]
    finally:
        context.close()
        app.stop()
    results = grade(resolve_assignment("fuzzy-q-iteration"), tmp_path / "class", tmp_path / "grades", jobs=2,
                    show_progress=False)
    assert [(r.task, r.points) for r in results][0] == ("small-basis", 4.0), "lab grade agrees with the page"
