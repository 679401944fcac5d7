"""Open every lesson in headless Chromium and save one screenshot each: what a learner sees.

    python scripts/gallery.py [--out gallery] [--lessons a,b] [--width 1400 --height 900] [--small]

Each lesson is picked in the same tab (as a learner would), its default run is waited for (a long one
is shown after `--learn` seconds), and the page is saved as <out>/<lesson>.png. Uses Debian's `chromium` (never a downloaded browser) and the test extras
(`pip install -e ".[test]"`: Playwright).
"""

import argparse
import shutil
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path[:0] = [str(ROOT), str(ROOT / "tests")]

from browser import CHROMIUM_FLAGS, free_port  # noqa: E402  (the browser tests' own flags: one place for them)

from lab.ui.app import LabApp  # noqa: E402


def wait_for(predicate, timeout: float, what: str):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return
        time.sleep(0.2)
    print(f"  (gave up waiting for {what} after {timeout:.0f} s)", file=sys.stderr)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("gallery"))
    parser.add_argument("--lessons", default="", help="comma-separated lesson ids (default: all)")
    parser.add_argument("--width", type=int, default=1400)
    parser.add_argument("--height", type=int, default=900)
    parser.add_argument("--timeout", type=float, default=120.0, help="seconds to wait for a lesson's first picture")
    parser.add_argument("--learn", type=float, default=40.0, help="seconds to let a long run learn before the picture")
    parser.add_argument("--small", action="store_true", help="save 256-colour PNGs (for the README)")
    args = parser.parse_args(argv)
    chromium = shutil.which("chromium")
    if chromium is None:
        print("gallery: Debian's chromium is not installed (apt-get install chromium)", file=sys.stderr)
        return 1
    from playwright.sync_api import sync_playwright

    args.out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as runs:
        app = LabApp(port=free_port(), runs_dir=Path(runs), animate=True)
        ids = [i for i in args.lessons.split(",") if i] or list(app.lessons)
        try:
            with sync_playwright() as p:
                browser = p.chromium.launch(executable_path=chromium, args=CHROMIUM_FLAGS)
                page = browser.new_context(viewport={"width": args.width, "height": args.height}).new_page()
                page.goto(app.url)
                dismiss = page.locator(".mantine-Notification-root .mantine-CloseButton-root")
                wait_for(lambda: app.sessions, 60, "the tab's session")
                session = next(iter(app.sessions.values()))
                for lesson_id in ids:
                    t0 = time.monotonic()
                    if session.lesson is None or session.lesson.id != lesson_id:
                        session.post(lambda i=lesson_id: session.picker.__setattr__("value", i) or session._load(i))
                    wait_for(lambda i=lesson_id: session.run is not None and session.run.lesson_id == i
                             and session.view.drawn != "–", args.timeout, f"{lesson_id}'s first picture")
                    # a run that learns for minutes (the online lessons) is shown after `--learn` seconds
                    wait_for(lambda: session.run.stopped, args.learn, f"{lesson_id}'s run to end")
                    time.sleep(3.0)  # the last frames reach the browser, the plant moves a little
                    if dismiss.count():  # viser's "software WebGL" notice covers the scene
                        dismiss.first.click()
                    path = args.out / f"{lesson_id}.png"
                    page.screenshot(path=str(path))
                    if args.small:
                        from PIL import Image

                        Image.open(path).convert("RGB").quantize(256).save(path, optimize=True)
                    print(f"{lesson_id}: {path} ({time.monotonic() - t0:.0f} s)")
                browser.close()
        finally:
            app.stop()
    return 0


if __name__ == "__main__":
    sys.exit(main())
