"""What a learner sees, in Chromium at 1440 × 900: every lesson in one tab, in order, with no control out of reach
and nothing of the previous lesson left on the page; charts that stay readable whatever their data; no chart
that means nothing for the run; greyed-out buttons that say why."""

import io
from pathlib import Path

import numpy as np
import pytest
from browser import choose, readout, wait_until
from conftest import lab_tab
from PIL import Image

from lab.lessons import all_lessons
from lab.ui import scene as sc

pytestmark = [pytest.mark.browser, pytest.mark.slow]
ARTIFACTS = Path(__file__).resolve().parent.parent / "test-artifacts"

# Panel elements that cut their content: overflow hidden (or clip) and more content than height.
HIDDEN_CONTENT = """() => [...document.querySelectorAll('div')].filter(el => {
    const cs = getComputedStyle(el);
    const cuts = ['hidden', 'clip'].includes(cs.overflowY);
    return cuts && el.clientHeight > 0 && el.scrollHeight > el.clientHeight + 4 && !el.querySelector('canvas');
}).map(el => ({text: el.innerText.slice(0, 80), content: el.scrollHeight, shown: el.clientHeight}))"""

# The Lesson tab's text cut at the panel's edge: an element wider than the narrative, not inside a box that scrolls.
CUT_TEXT = """() => { const panel = document.querySelector('.lab-narrative'); if (!panel) return ['no narrative'];
    const edge = panel.getBoundingClientRect().right + 1;
    return [...document.querySelectorAll('.lab-narrative *, #source-panel *')].filter(e => {
        if (e.getBoundingClientRect().right <= edge || e.getBoundingClientRect().width === 0) return false;
        for (let p = e.parentElement; p; p = p.parentElement) if (['auto', 'scroll'].includes(getComputedStyle(p).overflowX)
            && p.getBoundingClientRect().right <= edge) return false;
        return true;
    }).map(e => e.tagName + ': ' + (e.textContent || '').slice(0, 40)); }"""

# Is the label at its own centre the topmost element there (not covered, not cut off by a folder)?
REACHABLE = """(el) => {
    el.scrollIntoView({block: 'center'});
    const r = el.getBoundingClientRect();
    const hit = document.elementFromPoint(r.left + Math.min(r.width / 2, 20), r.top + r.height / 2);
    return r.height > 0 && r.top >= 0 && r.bottom <= window.innerHeight && !!hit && (el.contains(hit) || hit.contains(el)
        || el.closest('.mantine-Flex-root') === hit.closest('.mantine-Flex-root'));
}"""


@pytest.fixture(scope="module")
def tab(tmp_path_factory, browser):
    """A lab of its own and one tab on it, at 1440 × 900."""
    yield from lab_tab(tmp_path_factory, browser, 1440, 900)


def show(page, session, lesson_id: str) -> None:
    choose(page, "lesson", lesson_id)
    wait_until(lambda: session.lesson.id == lesson_id, what=f"the lesson {lesson_id}")


def pause(page, session) -> None:
    """Pause the lesson's run, as a learner reading the page would (a run that has stopped already stays so)."""
    if session.playing and not session.run.stopped:
        page.get_by_role("button", name="Pause").click()
        wait_until(lambda: not session.playing, what="the run paused")


def labels_of(session) -> list[str]:
    return [h.label for c in session.controls.values() for h in c.handles]


def test_every_lesson_in_turn_shows_all_its_controls_and_nothing_of_the_lesson_before(tab):
    page, session = tab
    before = readout(page, "recording")
    for lesson in all_lessons():
        show(page, session, lesson.id)
        wait_until(lambda: before not in " ".join(page.locator("#readout-recording").all_inner_texts()),
                   what=f"{lesson.id}: the previous lesson's readouts gone")
        wait_until(lambda: getattr(session.run, "lesson_id", None) == lesson.id
                   or "could not start" in page.locator("body").inner_text(), timeout=120,
                   what=f"{lesson.id}: its run")
        if session.run is not None:
            wait_until(lambda: lesson.id in readout(page, "recording"), what=f"{lesson.id}: its readouts")
            before = readout(page, "recording")
            pause(page, session)  # what the walk checks needs no more iterates; the page's drawing gets the cores
        labels = labels_of(session)
        wait_until(lambda: all(page.get_by_text(label, exact=True).count() for label in labels),
                   what=f"{lesson.id}: its controls on the page")
        # a folder opening animates its height for a moment; one stuck clipped stays so
        try:
            wait_until(lambda: page.evaluate(HIDDEN_CONTENT) == [], timeout=5, what="no panel hiding content")
        except AssertionError:
            raise AssertionError(f"{lesson.id}: a panel hides part of its content: {page.evaluate(HIDDEN_CONTENT)}")
        # the canvas resizes as the previous lesson's chart panel goes; the page frames it again on its report
        try:
            wait_until(lambda: framed_extent(session) >= 0.9, timeout=10, what="the scene framed")
        except AssertionError:
            raise AssertionError(f"{lesson.id}: the scene leaves most of the canvas empty "
                                 f"({framed_extent(session):.3f} of the way to the edge)") from None
        small = {name: round(px, 1) for name, px in caption_heights_px(session, 900).items() if px < 12}
        assert not small, f"{lesson.id}: captions under 12 px tall: {small}"
        try:
            page.get_by_role("tab", name="Lesson").click(timeout=30_000)
        except Exception as err:
            page.screenshot(path=str(ARTIFACTS / f"walk-{lesson.id}.png"))
            raise AssertionError(f"{lesson.id}: its Lesson tab cannot be clicked: {str(err)[:300]}") from None
        wait_until(lambda: page.locator(".lab-narrative").is_visible(), what=f"{lesson.id}: its narrative")
        assert page.evaluate(CUT_TEXT) == [], f"{lesson.id}: the Lesson tab cuts text at the panel's edge"
        page.get_by_role("tab", name="Lab").click()
        for label in labels:
            element = page.locator("label").get_by_text(label, exact=True).first
            if not element.count():
                element = page.get_by_text(label, exact=True).first
            try:
                wait_until(lambda e=element: e.evaluate(REACHABLE), timeout=5, what="the control in view")
            except AssertionError:
                raise AssertionError(f"{lesson.id}: the control {label!r} cannot be brought into view") from None
            assert session.lesson.id == lesson.id


def framed_extent(session) -> float:
    """How far across the canvas the lesson's scene box reaches (1 = the edge), seen by the tab's own camera."""
    camera = session.client.camera
    wait_until(lambda: abs(camera.fov - sc.FRAMING_FOV) < 1e-6, what="the page's camera set")
    corners = np.array(np.meshgrid(*zip(*session.view.framed_box), indexing="ij")).reshape(3, -1).T
    return float(np.abs(sc.project(corners, camera.position, camera.look_at, camera.fov, camera.aspect)).max())


def caption_heights_px(session, canvas_px: int) -> dict[str, float]:
    """Each scene caption's height on the canvas, in pixels, seen by the tab's own camera."""
    camera = session.client.camera
    return {name: float(box[3] - box[1]) / 2 * canvas_px for name, (text, pos, anchor, height) in
            session.view.captions.items()
            if (box := sc.caption_screen_box(text, pos, anchor, height, camera.position, camera.look_at, camera.fov,
                                             camera.aspect)) is not None}


def chart_pixels(page, chart_id: str) -> np.ndarray:
    element = page.locator(f"#{chart_id}")
    element.scroll_into_view_if_needed()
    return np.asarray(Image.open(io.BytesIO(element.screenshot())).convert("RGB")).astype(int)


def test_a_chart_with_a_diverged_iterate_keeps_short_ticks_and_shows_the_part_that_converges(tab):
    """aircraft-riccati: K₀ = 0 does not stabilize (return −3.6e24); the converging returns −493 … −55.8 fill the
    chart, the diverged one is a mark on its lower edge with a line that says so."""
    page, session = tab
    show(page, session, "aircraft-riccati")
    wait_until(lambda: session.run is not None and session.run.summary is not None, timeout=120, what="the run")
    chart = page.locator("#return-chart")
    wait_until(lambda: chart.locator(".off-scale").count() == 1, what="the diverged iterate marked")
    ticks = chart.locator(".ytick").all_text_contents()
    assert ticks[0] == "−500" and all(len(t) <= 5 for t in ticks), ticks
    assert "1 value off the scale, down to −3.6e24" in chart.locator(".off-scale-note").text_content()
    ARTIFACTS.mkdir(exist_ok=True)
    page.locator("#return-chart").screenshot(path=str(ARTIFACTS / "page-return-chart-aircraft.png"))
    pixels = chart_pixels(page, "return-chart")
    red = (pixels[..., 0] > 150) & (pixels[..., 1] < 90) & (pixels[..., 2] < 90)  # the return series, #c0392b
    rows = np.flatnonzero(red.any(axis=1))
    assert rows.size and (rows.max() - rows.min()) > 0.4 * pixels.shape[0], "the converging part is a flat line"


def test_charts_that_mean_nothing_for_the_run_are_not_shown(tab):
    page, session = tab
    show(page, session, "pendulum-lqr-balance")  # the Riccati solution in one step: no iterations to plot
    wait_until(lambda: session.run is not None and session.run.summary is not None, timeout=60, what="the run")
    wait_until(lambda: not page.locator("#delta-chart").is_visible(), what="no δ chart for one iterate")
    assert not page.locator("#return-chart").is_visible()
    assert "solved directly in one step" in readout(page, "stopped-by")
    show(page, session, "avi-vs-api")
    wait_until(lambda: page.locator("#changes-chart").is_visible(), timeout=60, what="LSPI's greedy actions changed")
    choose(page, "method", "fitted_q_iteration")  # fitted Q-iteration has no policy to change between iterations
    wait_until(lambda: getattr(session.run, "config", None) is not None
               and session.run.config.algorithm.name == "fitted_q_iteration", timeout=60, what="the FQI run")
    wait_until(lambda: not page.locator("#changes-chart").is_visible(), what="the changes chart hidden for FQI")
    assert page.locator("#delta-chart").is_visible()


def test_a_greyed_out_submit_says_why(tab):
    page, session = tab
    show(page, session, "pendulum-fuzzy-q-iteration")
    note = page.locator("#assignment-why-not")
    wait_until(lambda: note.count() and note.is_visible(), what="the assignment folder's note")
    assert "started without a submissions folder" in note.inner_text() and "--submissions" in note.inner_text()


WIDE = """(id) => { const c = document.getElementById(id).getBoundingClientRect();
    const tick = document.getElementById(id).querySelector('.xtick').getBoundingClientRect();
    return {left: c.left, right: c.right, width: c.width, tick: tick.height}; }"""


def test_a_lesson_of_charts_draws_them_wide_beside_its_controls(tab):
    """curse-of-dimensionality has no scene: its two charts take the canvas's place, wide (they and the controls
    77 % of the window), with text as large as the panel's, left of the controls and not under them."""
    page, session = tab
    show(page, session, "curse-of-dimensionality")
    wait_until(lambda: session.run is not None and session.run.summary is not None, timeout=120, what="the study")
    controls_left = page.get_by_text("why it stopped", exact=True).bounding_box()["x"]
    for chart in ("sweep-chart", "memory-chart"):
        wait_until(lambda c=chart: page.locator(f"#{chart} polyline").count() > 0, what=f"{chart} drawn")
        box = page.evaluate(WIDE, chart)
        assert box["width"] > 0.45 * 1440, f"{chart}: {box['width']:.0f} px of a 1440-px window"
        assert box["right"] <= controls_left, f"{chart} runs under the controls"
        assert box["tick"] >= 11, f"{chart}: its tick labels are {box['tick']:.1f} px tall"
