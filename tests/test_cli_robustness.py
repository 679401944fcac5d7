"""The CLI under bad input, signals and full disks: one line and a known exit code, never a traceback or a lost run.

Exit codes: 0 done, 1 the algorithm refused its data or the files could not be written, 2 invalid
input, 130 Ctrl-C, 143 SIGTERM. Every summary.json is strict JSON.
"""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import fill
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from lab.__main__ import main
from lab.config import field_paths
from lab.recording import read_recording

ROOT = Path(__file__).resolve().parent.parent


def strict_load(path: Path) -> dict:
    def refuse(token):
        raise ValueError(f"{path} holds {token}, which is not JSON")

    return json.loads(path.read_text(), parse_constant=refuse)


def complete_run(out: Path) -> dict:
    """The three files of a finished (or interrupted) run, each whole and readable."""
    summary = strict_load(out / "summary.json")
    with np.load(out / "params.npz") as params:
        assert params.files and all(np.isfinite(params[k]).all() for k in params.files), params.files
    read_recording(out / "run.rrd")  # Rerun's own reader
    assert not list(out.glob("*.part")) and not list(out.glob(".*.tmp"))
    return summary


# -- random values of every kind for every key ---------------------------------------------------------

# Keys that size the work stay where the run is quick: the run budget (lab/budget.py) bounds them at
# 30 minutes, which is no time for a property test; their validation is exercised separately below.
WORK_KEYS = {"algorithm.max_iter"}
KEYS = sorted(set(field_paths()) - WORK_KEYS)
LESSONS = ["pendulum-fuzzy-q-iteration", "aircraft-riccati", "scalar-lqr-discount", "cleaning-robot-q-iteration",
           "pendulum-sarsa", "acrobot-lqr-balance"]

scalars = st.one_of(
    st.none(), st.booleans(), st.integers(-10**20, 10**20), st.sampled_from([0, 1, 2, 3, 5, 41, -1]),
    st.floats(allow_nan=True, allow_infinity=True), st.sampled_from([1e308, -1e308, 1e-300, 0.5, 0.98, 3.0]),
    st.text(max_size=12), st.sampled_from(["interpolation", "rbf", "tiles", "uniform", "lspi", "quadratic"]),
)
values = st.one_of(scalars, st.lists(scalars, max_size=6))


def as_set_text(value) -> str:
    """How a teacher would type the value after `--set key=`: JSON (NaN and Infinity as Python's json writes)."""
    return value if isinstance(value, str) else json.dumps(value)


@settings(max_examples=60, deadline=None, derandomize=True, suppress_health_check=list(HealthCheck))
@given(lesson=st.sampled_from(LESSONS), sets=st.lists(st.tuples(st.sampled_from(KEYS), values), min_size=1,
                                                      max_size=2))
def test_any_value_for_any_key_gives_a_run_or_one_line(tmp_path_factory, capfd, lesson, sets):
    out = tmp_path_factory.mktemp("prop") / "out"
    args = ["run", lesson, "--out", str(out), "--quiet", "--set", "algorithm.max_iter=2"]
    for key, value in sets:
        args += ["--set", f"{key}={as_set_text(value)}"]
    code = main(args)
    err = capfd.readouterr().err
    assert "Traceback" not in err, err
    assert code in (0, 1, 2), (code, err)
    if code == 0:
        complete_run(out)
    else:
        lines = err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("lab: "), err
        if code == 2:
            assert not (out / "summary.json").exists()
        elif (out / "summary.json").exists():  # 1: the algorithm refused its data; its partial run is whole
            complete_run(out)


@settings(max_examples=80, deadline=None, derandomize=True)
@given(key=st.sampled_from(sorted(field_paths())), value=values)
def test_validation_accepts_only_runs_within_the_budget(key, value):
    from lab import budget, registry
    from lab.config import ConfigError
    from lab.lessons import resolve

    lesson = resolve("pendulum-fuzzy-q-iteration")
    try:
        config = lesson.experiment_config({key: value})
    except ConfigError as err:
        assert "\n" not in str(err) and str(err)
        return
    e = registry.estimate(config)
    assert e.bytes <= budget.MEMORY_BUDGET_BYTES and e.seconds <= budget.TIME_BUDGET_S
    assert json.loads(json.dumps(config.model_dump(mode="json"), allow_nan=False))


@pytest.mark.parametrize("args, names", [
    (["--set", "samples=2000000"], "samples (2000000)"),
    (["--set", "algorithm.max_iter=1000000", "--set", "approximator.grid=[401,201]"], "algorithm.max_iter"),
])
def test_work_beyond_the_budget_is_refused_before_it_starts(tmp_path, capfd, args, names):
    lesson = "pendulum-lspi" if "samples" in args[1] else "pendulum-fuzzy-q-iteration"
    assert main(["run", lesson, "--out", str(tmp_path / "o"), *args]) == 2
    err = capfd.readouterr().err.strip()
    assert names in err and ("GiB" in err or "h on this machine" in err) and "at most" in err
    assert not (tmp_path / "o").exists()


# -- the output folder ----------------------------------------------------------------------------------

@pytest.mark.parametrize("out, says, code", [
    ("", "empty path", 2),
    ("/dev/null", "is a file", 2),
    ("/dev/null/run", "lies under /dev/null", 2),
    ("/proc/run", "virtual file system", 2),
    ("/sys/run", "virtual file system", 2),
    ("x" * 300, "File name too long", 2),
])
def test_bad_output_folders_get_one_line(tmp_path, capfd, monkeypatch, out, says, code):
    monkeypatch.chdir(tmp_path)
    assert main(["run", "aircraft-riccati", "--out", out, "--quiet"]) == code
    err = capfd.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and says in err and "Traceback" not in err, err


def test_an_existing_run_is_kept_unless_forced(tmp_path, capfd):
    out = tmp_path / "run"
    assert main(["run", "aircraft-riccati", "--out", str(out), "--quiet"]) == 0
    first = (out / "summary.json").read_bytes()
    assert main(["run", "aircraft-riccati", "--out", str(out), "--quiet", "--set", "gamma=0.9"]) == 2
    assert "already holds a run" in capfd.readouterr().err and (out / "summary.json").read_bytes() == first
    assert main(["run", "aircraft-riccati", "--out", str(out), "--quiet", "--force", "--set", "gamma=0.9"]) == 0
    assert strict_load(out / "summary.json")["config"]["gamma"] == 0.9


def test_a_diverged_return_is_written_as_null_not_nan(tmp_path):
    from lab.files import strict_json

    text = strict_json({"return": float("-inf"), "values": np.array([1.0, np.nan]), "k": np.int64(3)})
    assert json.loads(text, parse_constant=lambda t: pytest.fail(t)) == {"return": None, "values": [1.0, None],
                                                                         "k": 3}


# -- signals ----------------------------------------------------------------------------------------

def start_lab(*args) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "lab", *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, cwd=ROOT, env={**os.environ, "PYTHONUNBUFFERED": "1"})


def wait_for_handlers(proc, timeout: float = 30) -> None:
    """Until the process catches SIGTERM (bit 15 of SigCgt): `lab` installs its handlers before any heavy import."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        status = Path(f"/proc/{proc.pid}/status").read_text()
        caught = int(next(line.split()[1] for line in status.splitlines() if line.startswith("SigCgt:")), 16)
        if caught & (1 << (signal.SIGTERM - 1)):
            return
        time.sleep(0.005)
    raise AssertionError("the lab never installed its signal handlers")


def wait_for_progress(proc, iterations: int = 3, timeout: float = 120) -> int:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        line = proc.stderr.readline()
        if ": iteration " in line:
            k = int(line.split(": iteration ")[1].split()[0])
            if k >= iterations:
                return k
    raise AssertionError("the run never reported progress")


LONG_RUN = ["run", "pendulum-fuzzy-q-iteration", "--set", "gamma=0.9999", "--set", "algorithm.tol=0",
            "--set", "algorithm.max_iter=100000", "--set", "approximator.grid=[201,101]"]


@pytest.mark.slow
@pytest.mark.parametrize("sig, code", [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
@pytest.mark.parametrize("moment", ["imports", "sweeps"])
def test_a_signal_at_any_moment_exits_with_one_line_and_complete_files(tmp_path, sig, code, moment):
    out = tmp_path / "run"
    proc = start_lab(*LONG_RUN, "--out", str(out))
    if moment == "imports":
        wait_for_handlers(proc)  # the lab's handlers are in; numpy, pydantic, rerun and mujoco are still loading
    else:
        wait_for_progress(proc)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == code, err
    assert len(err.strip().splitlines()) <= 2 and "Traceback" not in err, err  # (a progress line may precede)
    assert err.strip().splitlines()[-1].startswith("lab: ")
    if (out / "summary.json").exists():
        summary = complete_run(out)
        assert summary["interrupted"] and summary["iterations"] == len(summary["history"])
    else:
        assert "before the run started" in err and not (out.exists() and any(out.iterdir()))


@pytest.mark.slow
def test_sigterm_during_setup_of_a_large_sample_set(tmp_path):
    """LSPI draws and featurizes its samples before the first iterate: a signal then still ends cleanly."""
    out = tmp_path / "run"
    proc = start_lab("run", "pendulum-lspi", "--out", str(out), "--set", "samples=100000", "--set",
                     "approximator.grid=[21,15]")
    deadline = time.monotonic() + 60
    while not (out / "run.rrd.part").exists() and time.monotonic() < deadline:
        time.sleep(0.02)
    time.sleep(0.3)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 143 and "Traceback" not in err, err
    summary = complete_run(out)
    assert summary["interrupted"]


# -- a full disk ----------------------------------------------------------------------------------------

def test_a_run_into_a_full_disk_is_refused_before_it_starts(small_disk, capfd):
    fill(small_disk, leave=8 << 20)
    assert main(["run", "aircraft-riccati", "--out", str(small_disk / "run"), "--quiet"]) == 1
    err = capfd.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "MiB free" in err
    assert not (small_disk / "run").exists()


def test_a_disk_that_fills_during_the_run_leaves_no_corrupt_files(small_disk):
    from lab.files import OutputError
    from lab.lessons import resolve
    from lab.runner import Run

    config = resolve("pendulum-fuzzy-q-iteration").experiment_config({"approximator.grid": [101, 51]})
    run = Run("pendulum-fuzzy-q-iteration", config, small_disk / "run")
    fill(small_disk)
    with pytest.raises(OutputError, match="No space left|no space left"):
        while run.step() is not None:
            pass
        run.finish()
    assert sorted(p.name for p in (small_disk / "run").iterdir()) == []
