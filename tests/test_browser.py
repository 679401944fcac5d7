"""The real page in a real browser: load, change γ, watch it re-converge; sessions; bad input; teardown."""

import threading
from pathlib import Path

import numpy as np
import pytest

from browser import CHROMIUM_FLAGS, chromium_path, free_port, number_box, readout, text_box, type_into, wait_until
from lab.recording import read_recording
from lab.ui.app import LabApp

pytestmark = [pytest.mark.browser, pytest.mark.slow]
ARTIFACTS = Path(__file__).resolve().parent.parent / "test-artifacts"


@pytest.fixture(scope="module")
def app(tmp_path_factory):
    runs = tmp_path_factory.mktemp("runs")
    lab = LabApp(port=free_port(), runs_dir=runs, animate=False)
    yield lab
    lab.stop()


@pytest.fixture(scope="module")
def browser():
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=chromium_path(), args=CHROMIUM_FLAGS)
        yield b
        b.close()


def open_page(browser, app):
    context = browser.new_context(viewport={"width": 1400, "height": 900})
    page = context.new_page()
    page.goto(app.url)
    wait_until(lambda: readout(page, "state") == "converged", what="the default run to converge")
    return context, page


def session_of(app, before: set[int]):
    return wait_until(lambda: next((s for cid, s in app.sessions.items() if cid not in before), None),
                      what="a new session")


def rrd_gamma(path: Path) -> float:
    return read_recording(path)["/__properties/config"][0].to_pydict()["gamma"][0][0]


def test_change_gamma_reruns_converges_and_records(app, browser):
    before = set(app.sessions)
    context, page = open_page(browser, app)
    session = session_of(app, before)
    first = session.run
    assert readout(page, "gamma") == "0.98" and int(readout(page, "k")) == first.last.k

    type_into(number_box(page, "γ (discount)"), "0.9")
    wait_until(lambda: readout(page, "gamma") == "0.9", what="the new run to start")
    wait_until(lambda: readout(page, "state") == "converged", what="the new run to converge")
    k_new = int(readout(page, "k"))
    assert 100 < k_new < first.last.k  # γ = 0.9 converges in fewer sweeps (~150 vs 668)

    new = session.run
    assert new is not first and first.recorder.closed
    assert rrd_gamma(first.recording) == 0.98
    wait_until(lambda: new.summary is not None, what="the new run's summary")
    assert rrd_gamma(new.recording) == 0.9
    ARTIFACTS.mkdir(exist_ok=True)
    shot = ARTIFACTS / "page-pendulum-fuzzy-q-iteration.png"
    page.screenshot(path=str(shot))
    canvas = page.locator("canvas").first.screenshot()
    assert distinct_colors(canvas) > 200, "the 3D canvas looks blank"
    context.close()


def distinct_colors(png: bytes) -> int:
    import io

    import imageio.v3 as iio  # viser's own image dependency

    pixels = iio.imread(io.BytesIO(png))[..., :3].reshape(-1, 3)
    return len(np.unique(pixels, axis=0))
