"""`lab view RUN`: a recording served to Rerun's web viewer on 127.0.0.1, at an address that opens on the
recording (not on the viewer's welcome screen), stopped by Ctrl-C; bad input in one line."""

import io
import signal
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import numpy as np
import pytest
from browser import CHROMIUM_FLAGS, chromium_path, free_port, wait_until
from PIL import Image

from lab.lessons import resolve
from lab.runs.recording import SIGNAL_COLORS
from lab.runs.runner import run_lesson

ARTIFACTS = Path(__file__).resolve().parent.parent / "test-artifacts"

LAB = [sys.executable, "-m", "lab"]


@pytest.fixture(scope="module")
def recording(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("view") / "run"
    run_lesson("aircraft-riccati", resolve("aircraft-riccati").experiment_config({}), str(out), show_progress=False)
    return out


@pytest.fixture
def viewer(recording):
    web, grpc = free_port(), free_port()
    process = subprocess.Popen([*LAB, "view", str(recording), "--port", str(web), "--grpc-port", str(grpc)],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    line = process.stdout.readline() + process.stdout.readline()
    yield process, line.split()[-1] if "http://" in line else line, web, grpc
    if process.poll() is None:  # Ctrl-C: the command stops its viewer (a kill would leave the viewer running)
        process.send_signal(signal.SIGINT)
        process.wait(15)


def test_the_address_printed_opens_the_recording_and_ctrl_c_stops_the_viewer(viewer):
    process, url, web, grpc = viewer
    assert url == (f"http://127.0.0.1:{web}/?url=rerun%2Bhttp%3A%2F%2F127.0.0.1%3A{grpc}%2Fproxy"), url
    with urllib.request.urlopen(f"http://127.0.0.1:{web}/", timeout=10) as answer:
        assert answer.status == 200
    listening = subprocess.run(["ss", "-ltnH"], capture_output=True, text=True).stdout
    assert f"127.0.0.1:{web} " in listening and f"127.0.0.1:{grpc} " in listening  # this machine only
    assert f"0.0.0.0:{web} " not in listening and f"0.0.0.0:{grpc} " not in listening
    process.send_signal(signal.SIGINT)
    assert process.wait(15) == 130
    time.sleep(0.5)
    assert f":{web} " not in subprocess.run(["ss", "-ltnH"], capture_output=True, text=True).stdout


@pytest.mark.parametrize("target, says", [("no-such-run", "neither a run folder holding run.rrd nor an .rrd file"),
                                          ("summary", "neither a run folder")])
def test_what_is_not_a_recording_gets_one_line(recording, target, says):
    path = recording / "summary.json" if target == "summary" else recording.parent / target
    r = subprocess.run([*LAB, "view", str(path)], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and says in r.stderr and len(r.stderr.strip().splitlines()) == 1 and not r.stdout


@pytest.mark.browser
@pytest.mark.slow
def test_the_viewer_opens_on_the_runs_own_charts_in_chromium(viewer):
    """The LQR layout's first chart, log₁₀ ‖P_j − P*‖_F per iteration, is drawn (Rerun's purple line in the top left
    panel): the viewer shows the run, not its welcome screen. Rerun's web viewer renders slowly in SwiftShader: a
    small window and a long screenshot timeout."""
    from playwright.sync_api import sync_playwright

    _, url, _, _ = viewer
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=chromium_path(), args=CHROMIUM_FLAGS)
        page = browser.new_context(viewport={"width": 1000, "height": 700}).new_page()
        page.goto(url)

        def purple_pixels() -> int:
            shot = np.asarray(Image.open(io.BytesIO(page.screenshot(timeout=120_000))).convert("RGB")).astype(int)
            panel = shot[60:150, 10:330]
            return int(((panel[..., 0] > 140) & (panel[..., 2] > 140) & (panel[..., 1] < 110)).sum())

        def rollout_pixels() -> int:
            """The final rollout's first state (SIGNAL_COLORS[0]) in the left column's bottom panel, on the viewer's
            own timeline (`iteration`)."""
            shot = np.asarray(Image.open(io.BytesIO(page.screenshot(timeout=120_000))).convert("RGB")).astype(int)
            ARTIFACTS.mkdir(exist_ok=True)
            Image.fromarray(shot.astype(np.uint8)).save(ARTIFACTS / "viewer-aircraft-riccati.png")
            panel = shot[shot.shape[0] // 2:, :shot.shape[1] // 3]
            share = (255 - panel) / (255 - np.array(SIGNAL_COLORS[0]))  # Rerun fills bars translucent over white
            return int(((share.min(axis=-1) > 0.15) & (np.ptp(share, axis=-1) < 0.06)).sum())

        try:
            assert wait_until(lambda: purple_pixels() > 100, timeout=180, interval=2, what="the run's first chart")
            assert wait_until(lambda: rollout_pixels() > 200, timeout=60, interval=2, what="the rollout's chart")
        finally:
            browser.close()
