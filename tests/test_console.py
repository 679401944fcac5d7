"""The teacher's console in a real browser: the token, the class table and plot, a preset pushed to two student
tabs, a locked control that neither the page nor a crafted message can change; no path outside the lab served."""

import time
import urllib.error
import urllib.request

import pytest
from browser import choose, free_port, readout, text_box, type_into, wait_until
from student import Student

from lab.ui.app import LabApp

pytestmark = [pytest.mark.browser, pytest.mark.slow]


@pytest.fixture(scope="module")
def app(tmp_path_factory):
    lab = LabApp(port=free_port(), runs_dir=tmp_path_factory.mktemp("runs"), animate=False,
                 teacher_port=free_port())
    yield lab
    lab.stop()


def open_page(browser, url: str):
    context = browser.new_context(viewport={"width": 1400, "height": 900})
    page = context.new_page()
    page.goto(url)
    return context, page


def student_tab(app, browser, name: str):
    before = set(app.sessions)
    context, page = open_page(browser, app.url)
    wait_until(lambda: readout(page, "state") == "converged", what="the student's first run")
    session = wait_until(lambda: next((s for c, s in app.sessions.items() if c not in before), None),
                         what="the tab's session")
    type_into(text_box(page, "your name"), name)
    wait_until(lambda: session.student_name == name, what=f"{name}'s name at the server")
    return context, page, session


def test_the_console_needs_the_token(app, browser):
    context, page = open_page(browser, app.console.url)
    try:
        text_box(page, "token").wait_for(timeout=30_000)
        assert page.locator("#class-table").count() == 0
        type_into(text_box(page, "token"), "guess")
        page.get_by_role("button", name="open the console").click()
        page.get_by_text("not the token this server printed").wait_for(timeout=30_000)
        assert page.locator("#class-table").count() == 0
        type_into(text_box(page, "token"), app.token)
        page.get_by_role("button", name="open the console").click()
        page.locator("#class-table").wait_for(timeout=30_000)
        # the class is what the console shows: its chart is wide, left of the controls and not under them
        chart = page.locator("#class-chart").bounding_box()
        controls = page.get_by_role("button", name="push to every student").bounding_box()
        assert chart["width"] > 0.45 * 1400 and chart["x"] + chart["width"] <= controls["x"], (chart, controls)
    finally:
        context.close()
    assert app.token not in app.url


def test_a_preset_reaches_every_student_and_a_locked_control_stays_locked(app, browser):
    tabs = [student_tab(app, browser, name) for name in ("Ada", "Grace")]
    context, console = open_page(browser, app.console.url)
    try:
        type_into(text_box(console, "token"), app.token)
        console.get_by_role("button", name="open the console").click()
        table = console.locator("#class-table")
        wait_until(lambda: table.count() and "Ada" in table.inner_text() and "Grace" in table.inner_text(),
                   what="both students in the console")
        assert console.locator("#class-chart circle.marker").count() == 2, "one point per student"

        choose(console, "lesson", "pendulum-fuzzy-q-iteration")
        type_into(text_box(console, "parameters"), "gamma=0.95; approximator.grid=[31,21]")
        console.locator("label").filter(has_text="γ (discount)").first.click()  # its lock checkbox
        console.get_by_role("button", name="push to every student").click()
        console.get_by_text("preset 1 pushed to").first.wait_for(timeout=30_000)

        for _, page, session in tabs:
            wait_until(lambda p=page: readout(p, "gamma") == "0.95", what="the preset's run in each student's page")
            wait_until(lambda s=session: s.run.config.approximator.grid == [31, 21] and s.run.stopped,
                       what="the preset's run to finish")
            # viser greys a slider but never the number box beside it: a locked slider gives its place to a greyed
            # box that holds its value and says it is locked
            locked = text_box(page, "γ (discount), locked")
            wait_until(lambda p=page, b=locked: b.is_visible() and b.is_disabled() and b.input_value() == "0.95",
                       what="the locked γ shown as a greyed box with its value")
            assert not page.locator("label").get_by_text("γ (discount)", exact=True).is_visible(), "the slider hidden"
            page.get_by_text("γ (discount): locked by the teacher").first.wait_for(timeout=30_000)
        wait_until(lambda: "0.95" in table.inner_text() and "approximator.grid=[31, 21]" in table.inner_text(),
                   what="the console's table showing the preset's runs")
        runs_of_ada = tabs[0][2].runs_started

        # A tab opened after the push opens on the preset; a crafted message for its locked γ is refused at the
        # server, and its socket cannot reach another student's widgets.
        before = set(app.sessions)
        student = Student(app.url)
        try:
            late = wait_until(lambda: next((s for c, s in app.sessions.items() if c not in before), None),
                              what="the late student's session")
            wait_until(lambda: late.run is not None and late.run.config.gamma == 0.95, what="the preset in a new tab")
            run = late.run
            student.send_value(late.controls["gamma"].handles[0], 0.9)
            wait_until(lambda: "locked by the teacher" in late.status.content, what="the refusal")
            student.send_value(tabs[0][2].controls["gamma"].handles[0], 0.9)  # Ada's slider, from this socket
            time.sleep(1.0)
            assert late.run is run and late.config.gamma == 0.95
            assert tabs[0][2].config.gamma == 0.95 and tabs[0][2].runs_started == runs_of_ada
        finally:
            student.close()

        type_into(text_box(console, "parameters"), "gamma=1.5")  # the console refuses what a page would, naming the key
        console.get_by_role("button", name="push to every student").click()
        console.get_by_text("not pushed: gamma: must lie in [0.5, 0.999]").first.wait_for(timeout=30_000)
        assert app.classroom.preset.number == 1
    finally:
        context.close()
        for c, _, _ in tabs:
            c.close()


@pytest.mark.parametrize("path", ["/../pyproject.toml", "/%2e%2e/%2e%2e/etc/passwd", "/runs/", "/..%5c..%5cREADME.md"])
def test_no_path_outside_the_page_is_served(app, path):
    for base in (app.url, app.console.url):
        with pytest.raises(urllib.error.HTTPError) as err:
            urllib.request.urlopen(base + path, timeout=10)
        assert err.value.code == 404
