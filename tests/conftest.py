import os

# One BLAS thread in the tests and every process they start (set before numpy loads BLAS), so that results and
# timings do not depend on the machine's core count.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from lab.experiments import QExperiment
from lab.lessons import resolve


def run_to_end(exp: QExperiment):
    """Consume an experiment's iterates with its own stopping rule; return the list of iterates."""
    out = []
    for it in exp.iterates():
        out.append(it)
        if exp.done(it):
            break
    return out


@pytest.fixture
def lesson_experiment():
    def make(lesson_id: str, **overrides) -> QExperiment:
        return QExperiment(resolve(lesson_id).experiment_config(overrides))

    return make


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


@pytest.fixture(scope="session", autouse=True)
def reference_cache(tmp_path_factory):
    """The exact references (lab/experiments/exact.py) the suite computes go to one folder of its own, shared by every test
    and every process the tests start, never to the user's ~/.cache."""
    folder = tmp_path_factory.mktemp("reference-cache")
    os.environ["BELLMAN_LAB_CACHE"] = str(folder)
    yield folder


@pytest.fixture(scope="session", autouse=True)
def every_summary_the_suite_writes_is_strict_json(tmp_path_factory):
    """After the last test: each summary.json written under the suite's temporary folders parses with a strict
    parser (no NaN or Infinity tokens), and is whole."""
    import json

    yield
    def refuse(token):
        raise ValueError(f"{token} is not JSON")

    bad = []
    for path in tmp_path_factory.getbasetemp().rglob("summary.json"):
        try:
            json.loads(path.read_text(), parse_constant=refuse)
        except ValueError as err:
            bad.append(f"{path}: {err}")
    assert not bad, bad


@pytest.fixture
def small_disk(tmp_path):
    """A 72 MiB tmpfs (root only): just above the 64 MiB a run asks for before it starts."""
    if os.geteuid() != 0 or shutil.which("mount") is None:
        pytest.skip("mounting a tmpfs needs root")
    mnt = tmp_path / "disk"
    mnt.mkdir()
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=72m", "tmpfs", str(mnt)], capture_output=True, text=True)
    if r.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {r.stderr.strip()}")
    yield mnt
    subprocess.run(["umount", "-l", str(mnt)], check=False)


def fill(disk: Path, leave: int = 0) -> Path:
    """Fill the disk up to `leave` free bytes."""
    ballast = disk / "ballast"
    with open(ballast, "ab") as f:
        while (free := shutil.disk_usage(disk).free) > leave:
            f.write(b"\0" * min(free - leave, 1 << 20))
    return ballast


@pytest.fixture(scope="module")
def browser():
    """Debian's Chromium, headless, driven by Playwright (never a downloaded browser): one per test module."""
    from browser import CHROMIUM_FLAGS, chromium_path
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=chromium_path(), args=CHROMIUM_FLAGS)
        yield b
        b.close()


@pytest.fixture(scope="module")
def own_tab(tmp_path_factory, browser):
    """A lab server of the test module's own (two workers), one browser tab on it after its default run, and the
    tab's server-side session: (page, session)."""
    yield from lab_tab(tmp_path_factory, browser, 1400, 900)


def lab_tab(tmp_path_factory, browser, width: int, height: int):
    """own_tab's server and tab, in a window of width × height."""
    from browser import free_port, readout, wait_until

    from lab.compute.executor import LocalExecutor
    from lab.ui.app import LabApp

    app = LabApp(port=free_port(), runs_dir=tmp_path_factory.mktemp("runs"), animate=False,
                 executor=LocalExecutor(2))
    context = browser.new_context(viewport={"width": width, "height": height})
    page = context.new_page()
    page.goto(app.url)
    wait_until(lambda: readout(page, "state") == "converged", what="the default run")
    session = wait_until(lambda: next(iter(app.sessions.values()), None), what="the session")
    yield page, session
    context.close()
    app.stop()
