"""What the learner sees, checked on the pixels: every lesson's charts draw each series they hold, after the
default run and after one parameter change; the panel keeps its order; captions stay on the canvas and apart;
tick labels read right; readouts follow the start set under View."""

import io
import time
from pathlib import Path

import imageio.v3 as iio
import numpy as np
import pytest
from browser import (
    choose,
    free_port,
    number_box,
    readout,
    text_box,
    type_into,
    wait_until,
)

from lab.lessons import all_lessons
from lab.ui import scene as sc
from lab.ui.app import LabApp
from lab.ui.plots import Plot, Series

pytestmark = [pytest.mark.browser, pytest.mark.slow]
ARTIFACTS = Path(__file__).resolve().parent.parent / "test-artifacts"
HIDE_LEGENDS = ".lab-chart .legend-swatch { display: none !important; }"  # a swatch is not a drawn line


@pytest.fixture(scope="module")
def lab_page(tmp_path_factory, browser):
    app = LabApp(port=free_port(), runs_dir=tmp_path_factory.mktemp("runs"), animate=False)
    context = browser.new_context(viewport={"width": 1400, "height": 900})
    page = context.new_page()
    page.goto(app.url)
    session = wait_until(lambda: next(iter(app.sessions.values()), None), what="the tab's session")
    wait_until(lambda: session.run is not None and session.view.drawn != "–", what="the first run")
    page.add_style_tag(content=HIDE_LEGENDS)
    yield app, page, session
    context.close()
    app.stop()


def hex_rgb(color: str) -> np.ndarray:
    color = color.lstrip("#")
    return np.array([int(color[i:i + 2], 16) for i in (0, 2, 4)])


def pixels_of(png: bytes, color: str, tolerance: int = 60) -> int:
    img = iio.imread(io.BytesIO(png))[..., :3].astype(int)
    return int((np.abs(img - hex_rgb(color)).sum(axis=2) < tolerance).sum())


def missing_series(page, chart_id: str, colors: dict[str, str]) -> list[str]:
    """The series (label → colour) of which the chart's pixels hold fewer than 3 (what a learner could not see).
    A chart redrawn while it is shot (a live run) counts as missing this time: callers retry."""
    from playwright.sync_api import Error

    try:  # a live chart is replaced at every redraw: scroll and measure whichever element is there now
        chart = page.locator(f"svg#{chart_id}").first
        chart.evaluate("e => e.scrollIntoView({block: 'center'})", timeout=5_000)
        box = chart.bounding_box(timeout=5_000)
        if box is None or box["width"] < 50:
            return ["(not laid out yet)"]
        png = page.screenshot(clip=box)
    except Error:  # detached by a redraw
        return ["(redrawn while shot)"]
    return [label for label, color in colors.items() if pixels_of(png, color) < 3]


def plots_of(session) -> list[Plot]:
    found = [session.plots.delta, session.plots.returns, session.plots.changes]
    exact = getattr(session.view, "exact", None)  # the exact-reference panel, when the run compares with Q*
    for holder in (session.view, getattr(session.view, "panel", None), exact if exact and exact.folder.visible else None):
        found += [p for v in vars(holder).values() for p in plots_in(v)] if holder is not None else []
    return [p for p in found if p.visible]


def plots_in(value) -> list[Plot]:
    """A Plot, or the Plots in a list of them (or of tuples holding them: a panel's charts per unit)."""
    if isinstance(value, Plot):
        return [value]
    if isinstance(value, (list, tuple)):
        return [p for item in value for p in plots_in(item)]
    return []


def series_with_data(plot: Plot) -> dict[str, str]:
    x, *ys = plot.data
    out = {}
    for s, y in zip(plot.series, ys):
        ok = np.isfinite(x) & np.isfinite(y) & ((y > 0) if plot.log_y else True)
        if ok.any():
            out[s.label] = s.color
    return out


def check_charts(page, session) -> None:
    """Each live chart draws every series it holds; each of the lesson's static charts draws the series in it."""
    plots = plots_of(session)
    for plot in plots:
        expected = series_with_data(plot)
        try:
            wait_until(lambda p=plot, e=expected: not missing_series(page, p.id, e), timeout=30,
                       what=f"{session.lesson.id}: chart {plot.id} to draw {sorted(expected)}")
        except AssertionError:
            ARTIFACTS.mkdir(exist_ok=True)
            page.screenshot(path=str(ARTIFACTS / f"failed-{session.lesson.id}-{plot.id}.png"))
            raise
    live = {p.id for p in plots}
    static = page.locator("svg.lab-chart").evaluate_all(
        """els => els.filter(e => e.checkVisibility()).map(e => [e.id, [...e.querySelectorAll('g.series')]
              .filter(g => g.querySelector('polyline, circle'))
              .map(g => [g.dataset.label, (g.querySelector('polyline') || g.querySelector('circle'))
              .getAttribute(g.querySelector('polyline') ? 'stroke' : 'fill')])])""")
    for chart_id, series in static:
        if chart_id not in live and series:
            wait_until(lambda c=chart_id, e=dict(series): not missing_series(page, c, e), timeout=30,
                       what=f"{session.lesson.id}: chart {chart_id} to draw {sorted(dict(series))}")


def check_panel_order(page, lesson_id: str) -> None:
    """Run above Parameters above View (when the lesson has one), the lesson's own folders and Plots below."""
    def top(title):
        loc = page.get_by_text(title, exact=True)
        return loc.first.bounding_box()["y"] if loc.count() and loc.first.is_visible() else None
    tops = [(t, top(t)) for t in ("Run", "Parameters", "View", "Plots")]
    shown = [(t, y) for t, y in tops if y is not None]
    assert [t for t, _ in shown][:2] == ["Run", "Parameters"], f"{lesson_id}: {tops}"
    assert [y for _, y in shown] == sorted(y for _, y in shown), f"{lesson_id}: folders out of order {tops}"


def check_captions(session) -> None:
    """Every caption lies on the canvas and over no other caption (projected with the browser's own camera)."""
    camera = session.client.camera
    fov, aspect = camera.fov, camera.aspect
    boxes = {name: sc.caption_screen_box(text, pos, anchor, height, camera.position, camera.look_at, fov, aspect)
             for name, (text, pos, anchor, height) in session.view.captions.items()}
    for name, (x0, y0, x1, y1) in boxes.items():
        assert -1 <= x0 and x1 <= 1 and -1 <= y0 and y1 <= 1, f"{session.lesson.id}: {name} leaves the canvas"
    names = sorted(boxes)
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            (ax0, ay0, ax1, ay1), (bx0, by0, bx1, by1) = boxes[a], boxes[b]
            overlap = min(ax1, bx1) - max(ax0, bx0) > 0 and min(ay1, by1) - max(ay0, by0) > 0
            assert not overlap, f"{session.lesson.id}: captions {a} and {b} overlap"


def one_change(session):
    """A control of the lesson and another value it allows: the first scalar number the page offers."""
    for key, control in session.controls.items():
        if control.kind not in ("number", "number-text"):
            continue
        lesson_control = session.lesson.controls[list(session.controls).index(key)]
        lo, hi = lesson_control.bounds()
        value = session.value_of(key)
        if control.integer:
            new = value + 1 if hi is None or value + 1 <= hi else value - 1
        elif lo is None or hi is None:
            new = value * 0.9 if value else 0.1
        else:  # a tenth of the range towards the farther bound, on the slider's steps
            step = lesson_control.step or (hi - lo) / 100
            target = value + (hi - lo) / 10 * (1 if hi - value > value - lo else -1)
            new = round(lo + round((target - lo) / step) * step, 9)
        return control, new
    return None, None


def wait_for_pictures(page, session, run=None) -> None:
    """Wait for a new run with a few iterates drawn; pause one that goes on (a learner pauses to read a chart)."""
    wait_until(lambda: session.run is not None and session.run is not run and session.view.drawn != "–"
               and session.run.lesson_id == session.lesson.id and session.view.run is session.run
               and (session.run.stopped or (session.run.last is not None and session.run.last.k >= 3)),
               timeout=240, what=f"{session.lesson.id}: a run with a few iterates drawn")
    if not session.run.stopped and session.playing:
        page.get_by_role("button", name="Pause").click()
        wait_until(lambda: not session.playing, what="the run to pause")
    time.sleep(0.5)  # the frame that draws them reaches the browser


def resume(page, session) -> None:
    if not session.playing and session.run is not None:
        page.get_by_role("button", name="Play").click()
        wait_until(lambda: session.playing, what="the run to play again")


@pytest.mark.parametrize("lesson_id", [lesson.id for lesson in all_lessons()])
def test_every_lesson_draws_its_charts_keeps_its_panel_order_and_its_captions_apart(lab_page, lesson_id):
    app, page, session = lab_page
    resume(page, session)  # whatever the test before left
    if session.lesson.id != lesson_id:
        choose(page, "lesson", lesson_id)
    wait_until(lambda: session.run is not None and session.run.lesson_id == lesson_id, what=f"{lesson_id} to load")
    if session.pacing.speed is not None:
        choose(page, "speed (iterations/s)", "max")
    wait_for_pictures(page, session)
    check_panel_order(page, lesson_id)
    check_charts(page, session)
    check_captions(session)

    resume(page, session)
    control, value = one_change(session)
    if control is None:
        return
    run = session.run
    box = number_box(page, control.label) if control.kind == "number" else text_box(page, control.label)
    type_into(box, f"{value:g}")
    wait_until(lambda: session.run is not run, timeout=60, what=f"{lesson_id}: a run with {control.label} = {value:g}")
    wait_for_pictures(page, session, run)
    assert session.value_of(control.key) == pytest.approx(value)
    check_charts(page, session)
    check_captions(session)
    ARTIFACTS.mkdir(exist_ok=True)
    page.screenshot(path=str(ARTIFACTS / f"lesson-{lesson_id}.png"))
    resume(page, session)


def test_a_start_set_under_view_is_what_the_readouts_evaluate(lab_page):
    """Pendulum LQR balance: from 0.9 rad the saturated LQR cannot catch the pendulum, and the readout says so."""
    app, page, session = lab_page
    if session.lesson.id != "pendulum-lqr-balance":
        choose(page, "lesson", "pendulum-lqr-balance")
    wait_for_pictures(page, session)
    assert readout(page, "success") == "yes" and "the lesson's start" in readout(page, "start")
    type_into(number_box(page, "start alpha"), "0.9")
    wait_until(lambda: "your start" in readout(page, "start"), what="the readout to follow the View's start")
    assert "alpha = 0.9" in readout(page, "start")
    assert readout(page, "success") == "no"
    assert "falls" in page.locator("#saturation-readout").inner_text()
    type_into(number_box(page, "start alpha"), "0.05")
    wait_until(lambda: readout(page, "success") == "yes", what="a start the LQR catches")


def test_tick_labels_keep_signs_small_values_and_decades(browser):
    """A real viser page with three charts: returns near −2000, values below 1e-3, a log axis over 1e-10 … 1e2."""
    import viser

    server = viser.ViserServer(host="127.0.0.1", port=free_port(), verbose=False)
    try:
        k = np.arange(1.0, 13.0)
        Plot(server.gui, "negative", "returns", "iteration", "return", [Series("return", "#c0392b")]).set(
            k, np.linspace(-2300, -1700, len(k)))
        Plot(server.gui, "small", "small", "iteration", "value", [Series("value", "#3b6fd4")]).set(
            k, np.linspace(0, 6e-4, len(k)))
        Plot(server.gui, "decades", "δ", "iteration", "δ", [Series("δ", "#3b6fd4")], log_y=True).set(
            k, np.logspace(2, -10, len(k)))
        context = browser.new_context(viewport={"width": 1200, "height": 900})
        page = context.new_page()
        page.goto(f"http://127.0.0.1:{server.get_port()}")
        ticks = lambda chart: page.locator(f"svg#{chart} text.ytick").all_text_contents()  # noqa: E731
        wait_until(lambda: page.locator("svg#decades").count(), what="the charts")
        assert ticks("negative") == ["−2.4k", "−2.2k", "−2.0k", "−1.8k", "−1.6k"]
        assert ticks("small") == ["0", "2e-4", "4e-4", "6e-4"]
        assert ticks("decades") == ["1e-10", "1e-8", "1e-6", "1e-4", "0.01", "1", "100"]
        png = page.locator("svg#negative").screenshot()
        assert pixels_of(png, "#c0392b") > 50  # the line itself
        context.close()
    finally:
        server.stop()


def test_a_resized_window_is_framed_again_with_every_caption_on_the_canvas(lab_page):
    app, page, session = lab_page
    resume(page, session)
    if session.lesson.id != "pendulum-fuzzy-q-iteration":
        choose(page, "lesson", "pendulum-fuzzy-q-iteration")
    wait_for_pictures(page, session)
    before = np.array(session.client.camera.position)
    page.set_viewport_size({"width": 1000, "height": 900})  # a narrower canvas: the row must be framed from further
    try:
        wait_until(lambda: abs(session.client.camera.aspect - session.framing.aspect) < 0.02
                   and np.linalg.norm(np.array(session.client.camera.position) - before) > 0.1,
                   what="the camera framed again for the narrower canvas")
        check_captions(session)
    finally:
        page.set_viewport_size({"width": 1400, "height": 900})
        resume(page, session)
