"""Slider change → new surface drawn, measured in the real browser; plant frame rate while a run goes on.

    python benchmarks/ui_latency.py [--changes 20]

For 41×21 and 101×51 grids, p50 and p95 over `--changes` changes of γ typed into the page:
in the browser, from the number box's input event (the page timestamps it) to the page showing
the new run's surface (the readout "drawn" changes in the same atomic update as the mesh; one
more animation frame is waited for); in the server, from the value's arrival to the new
surface being sent. Then, with a run going on at full speed, the frames per second the server sends
for the plant animation and the frames per second the browser renders.
"""

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
from browser import (  # noqa: E402
    CHROMIUM_FLAGS,
    chromium_path,
    free_port,
    number_box,
    readout,
    type_into,
    wait_until,
)

from lab.ui.app import LabApp  # noqa: E402

DRAWN_RUN = "() => (document.querySelector('#readout-drawn')?.textContent || '').split(' ·')[0]"


def latency(page, session, gammas) -> tuple[list[float], list[float]]:
    """(browser: input event → new surface on screen, server: value received → new surface sent), ms."""
    browser, server = [], []
    for g in gammas:
        before = page.evaluate(DRAWN_RUN)
        type_into(number_box(page, "γ (discount)"), f"{g:g}")
        page.wait_for_function(f"prev => ({DRAWN_RUN})() !== prev", arg=before, polling="raf", timeout=60_000)
        t1 = page.evaluate("new Promise(r => requestAnimationFrame(() => r(performance.now())))")
        browser.append(t1 - page.evaluate("window.__inputAt"))
        server.append(1e3 * (session.view.first_drawn_at - session.changed_at))
        time.sleep(0.35)  # past the debounce window: each change is a fresh one
    return browser, server


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--changes", type=int, default=20)
    args = ap.parse_args()
    from playwright.sync_api import sync_playwright

    app = LabApp(port=free_port(), runs_dir=Path(tempfile.mkdtemp()), animate=True)
    try:
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=chromium_path(), args=CHROMIUM_FLAGS)
            page = browser.new_page(viewport={"width": 1400, "height": 900})
            # The change starts when the number box fires its input event (it sends the value then):
            # the page timestamps it itself, so Playwright's own click-and-fill waits are not counted.
            page.add_init_script("document.addEventListener('input', () => { window.__inputAt = performance.now(); }, true);")
            page.goto(app.url)
            wait_until(lambda: readout(page, "state") == "converged", what="the first run")
            session = next(iter(app.sessions.values()))
            session.post(lambda: session._set_speed("max"))
            gammas = [0.95 + 0.002 * (i % 10) for i in range(args.changes)]
            print(f"slider change → new surface drawn, {args.changes} changes of γ (ms)")
            for grid in ((41, 21), (101, 51)):
                type_into(number_box(page, "grid alpha"), str(grid[0]))
                type_into(number_box(page, "grid alpha_dot"), str(grid[1]))
                wait_until(lambda: session.run.config.approximator.grid == list(grid), what="the grid change")
                time.sleep(0.5)
                for name, ms in zip(("in the browser", "in the server"), map(np.array, latency(page, session, gammas))):
                    print(f"  {grid[0]}×{grid[1]} {name:15s}: p50 {np.percentile(ms, 50):6.1f}  p95 {np.percentile(ms, 95):6.1f}"
                          f"  max {ms.max():6.1f}")
            # A run that keeps going: γ close to 1, tolerance 0.
            session.post(lambda: session._stage("algorithm.tol", 0.0))
            type_into(number_box(page, "γ (discount)"), "0.999")
            wait_until(lambda: session.run.config.gamma == 0.999 and session.run.config.algorithm.tol == 0.0,
                       what="the long run")
            f0, t0 = session.frames, time.monotonic()
            rendered = page.evaluate("""() => new Promise(r => { let n = 0; const t0 = performance.now();
                const tick = () => { n++; if (performance.now() - t0 < 5000) requestAnimationFrame(tick);
                else r(n / ((performance.now() - t0) / 1000)); }; requestAnimationFrame(tick); })""")
            sent = (session.frames - f0) / (time.monotonic() - t0)
            k = session.run.last.k
            print(f"plant animation while fuzzy Q-iteration runs (101×51, iteration {k}): server sends {sent:.1f} "
                  f"frames/s (target 20), the browser renders {rendered:.1f} frames/s (software WebGL)")
            browser.close()
    finally:
        app.stop()


if __name__ == "__main__":
    main()
