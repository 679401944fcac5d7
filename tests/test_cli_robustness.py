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
from lab.runs.recording import read_recording
from lab.spec.config import field_paths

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

# Keys that size the work stay where the run is quick: the run budget (lab/spec/budget.py) bounds them at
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
    from lab.lessons import resolve
    from lab.spec import budget, registry
    from lab.spec.config import ConfigError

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
    from lab.common.files import strict_json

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
    """Another program leaves the disk a few MiB: the next step stops the run (below the 8 MiB reserve), while its
    files still fit. (Filled to the last byte, rerun 0.41's file writer dies and its SDK then waits for ever in
    every later recording of the process: the reserve keeps the writer clear of that.)"""
    from lab.common.files import OutputError
    from lab.lessons import resolve
    from lab.runs.runner import Run

    config = resolve("pendulum-fuzzy-q-iteration").experiment_config({"approximator.grid": [101, 51]})
    run = Run("pendulum-fuzzy-q-iteration", config, small_disk / "run")
    fill(small_disk, leave=4 << 20)
    with pytest.raises(OutputError, match="no space left"):
        try:
            while run.step() is not None:
                pass
        finally:
            run.finish(interrupted=True)  # what run_lesson does with a run that stopped
    names = sorted(p.name for p in (small_disk / "run").iterdir())
    assert names in ([], ["params.npz", "run.rrd", "summary.json"]), names
    if names:
        assert complete_run(small_disk / "run")["interrupted"]


@pytest.mark.slow
@pytest.mark.parametrize("sig, code", [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_a_signal_inside_a_compiled_episode_ends_with_one_line(tmp_path, sig, code):
    """numba's dispatcher turns the handler's KeyboardInterrupt into `SystemError: CPUDispatcher(...) returned a
    result with an exception set`: that is still the stop, with its exit code and its partial run."""
    out = tmp_path / "run"
    proc = start_lab("run", "pendulum-q-learning", "--set", "algorithm.max_iter=20000", "--out", str(out))
    wait_for_progress(proc, iterations=200)  # compiled episodes, run back to back
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == code and "Traceback" not in err and "SystemError" not in err, err
    assert err.strip().splitlines()[-1].startswith("lab: ") and "partial run" in err
    assert complete_run(out)["interrupted"]


@pytest.mark.slow
@pytest.mark.parametrize("sig, code", [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_a_signal_after_the_run_ended_keeps_the_complete_run(tmp_path, sig, code):
    """A signal once the run's files are written (while it prints, or exits) still exits 130/143, says that the
    run is complete, and leaves it complete: never "nothing written", never killed by the signal."""
    out = tmp_path / "run"
    proc = start_lab("run", "scalar-lqr-discount", "--out", str(out))
    deadline = time.monotonic() + 120
    while not (out / "summary.json").exists() and time.monotonic() < deadline:
        time.sleep(0.001)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    if proc.returncode == 0:  # it had exited before the signal arrived
        return
    assert proc.returncode == code and "Traceback" not in err, (proc.returncode, err)
    assert "complete" in err.strip().splitlines()[-1] and "nothing written" not in err, err
    assert not complete_run(out)["interrupted"]


@pytest.mark.slow
def test_a_disk_that_fills_mid_run_stops_the_run_at_once_with_one_line(small_disk):
    out = small_disk / "run"
    proc = start_lab(*LONG_RUN, "--set", "approximator.grid=[101,51]", "--out", str(out))
    wait_for_progress(proc)
    fill(small_disk, leave=2 << 20)  # another program fills the disk
    filled = time.monotonic()
    _, err = proc.communicate(timeout=60)
    assert time.monotonic() - filled < 5, "it stopped at once, not after more computing"
    assert proc.returncode == 1 and "Traceback" not in err, err
    last = err.strip().splitlines()[-1]
    assert last.startswith("lab: ") and "no space left" in last.lower(), err
    names = sorted(p.name for p in out.iterdir())
    assert names in ([], ["params.npz", "run.rrd", "summary.json"]), names
    if names:
        assert complete_run(out)["interrupted"] and "partial run" in last


def test_a_sweep_whose_runs_have_no_return_prints_its_table(tmp_path, capfd):
    out = tmp_path / "sweep"
    code = main(["sweep", "aircraft-q-learning", "--set", "lqr.noise=0,0.1", "--out", str(out)])
    captured = capfd.readouterr()
    assert "Traceback" not in captured.err and code == 0, captured.err
    assert "lqr.noise=0 " in captured.out and "return          –" in captured.out and "not persistently" in \
        captured.out


def test_a_sweep_with_a_run_that_could_not_run_says_so_even_quietly(tmp_path, capfd, monkeypatch):
    import lab.compute.sweep

    rows = [{"samples": 5, "iterations": 30, "return": -1.0}, {"samples": 6, "iterations": None, "return": None,
                                                                "stopped": "the worker died"}]
    monkeypatch.setattr(lab.compute.sweep, "run_sweep", lambda *args, **kwargs: rows)
    assert main(["sweep", "pendulum-lspi", "--set", "samples=5,6", "--out", str(tmp_path / "s"), "--quiet"]) == 1
    captured = capfd.readouterr()
    assert captured.out == "" and captured.err.count("\n") == 1, captured
    assert "1 of 2 runs did not run (first: the worker died)" in captured.err


def test_a_setting_the_lesson_never_reads_is_said_to_do_nothing(tmp_path, capfd):
    out = tmp_path / "run"
    assert main(["run", "scalar-lqr-discount", "--set", "online.epsilon=0.2", "--set", "gamma=0.9", "--out",
                 str(out), "--quiet"]) == 0
    said = [line for line in capfd.readouterr().err.splitlines() if line.startswith("lab: ")]
    assert len(said) == 1 and "online.epsilon did nothing" in said[0] and "gamma" not in said[0], said
    assert strict_load(out / "summary.json")["config"]["gamma"] == 0.9
    assert main(["run", "scalar-lqr-discount", "--set", "gamma=0.9", "--out", str(tmp_path / "two"), "--quiet"]) == 0
    said = [line for line in capfd.readouterr().err.splitlines() if line.startswith("lab: ")]
    assert said == [], "a setting the run reads is not mentioned"


@pytest.mark.parametrize("value, says", [
    ("[" * 20000 + "]" * 20000, "at most 10000"),
    ("[" * 4000 + "]" * 4000, "nested 4000 deep"),
    ("1" * 5001, "more digits than this lab reads"),
    ("x" * 400_000, "at most 10000"),
])
def test_values_too_large_to_read_get_one_short_line(tmp_path, capfd, value, says):
    assert main(["run", "scalar-lqr-discount", "--set", f"gamma={value}", "--out", str(tmp_path / "o")]) == 2
    err = capfd.readouterr().err
    assert says in err and len(err) < 400 and err.count("\n") == 1 and "Traceback" not in err, err[:500]


def _lesson_copy(tmp_path, name="06-scalar-lqr-discount") -> Path:
    folder = tmp_path / "lessons"
    folder.mkdir(exist_ok=True)
    for ext in (".toml", ".md"):
        (folder / f"{name}{ext}").write_bytes((ROOT / "lab" / "lessons" / f"{name}{ext}").read_bytes())
    return folder / f"{name}.toml"


@pytest.mark.parametrize("spoil, says", [
    (lambda p: p.write_bytes(p.read_bytes() + b"\n# \xff\xfe\n"), "not UTF-8"),
    (lambda p: (p.with_suffix(".md").unlink(), p.with_suffix(".md").mkdir()), "is a folder"),
    (lambda p: p.write_text("x = " + "[" * 5000 + "]" * 5000 + "\n"), "nested too deeply"),
    (lambda p: (p.unlink(), p.symlink_to("/dev/zero")), "not a regular file"),
    (lambda p: p.write_text(p.read_text().replace('key = "gamma"\nmin = 0.05\nmax = 1.0',
                                                  'key = "gamma"\nmin = 0.9\nmax = 0.5', 1)), "must not exceed max"),
])
def test_lesson_files_that_cannot_be_read_get_one_line(tmp_path, capfd, spoil, says):
    path = _lesson_copy(tmp_path)
    spoil(path)
    assert main(["run", str(path), "--out", str(tmp_path / "o")]) == 2
    err = capfd.readouterr().err
    assert says in err and err.count("\n") == 1 and len(err) < 400 and "Traceback" not in err, err[:500]


raw_texts = st.one_of(
    st.text(max_size=40), st.binary(max_size=40).map(lambda b: b.decode("latin-1")),
    st.integers(1, 30000).map(lambda n: "[" * n + "]" * n), st.integers(1, 30000).map(lambda n: "[" * n),
    st.integers(4000, 20000).map(lambda n: "9" * n), st.integers(1, 500).map(lambda n: '{"a":' * n + "1" + "}" * n),
)


@settings(max_examples=60, deadline=None, derandomize=True, suppress_health_check=list(HealthCheck))
@given(key=st.sampled_from(["gamma", "actions", "approximator.grid", "reward.q", "lqr.k", "nonsense"]), text=raw_texts)
def test_any_text_after_set_gives_a_run_or_one_line(tmp_path_factory, capfd, key, text):
    out = tmp_path_factory.mktemp("raw") / "out"
    code = main(["run", "scalar-lqr-discount", "--out", str(out), "--quiet", "--set", "algorithm.max_iter=2",
                 "--set", f"{key}={text}"])
    err = capfd.readouterr().err
    assert "Traceback" not in err and code in (0, 1, 2), (code, err[:500])
    if code != 0:
        lines = err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("lab: ") and len(lines[0]) < 2000, err[:500]


@settings(max_examples=50, deadline=None, derandomize=True, suppress_health_check=list(HealthCheck))
@given(edits=st.lists(st.tuples(st.floats(0, 1), st.integers(0, 3), st.binary(min_size=0, max_size=6)), min_size=1,
                      max_size=4))
def test_a_lesson_file_spoiled_anywhere_gives_a_run_or_one_line(tmp_path_factory, capfd, edits):
    """Bytes cut, doubled or inserted anywhere in a real lesson file: its run, or exit 2 with one line."""
    path = _lesson_copy(tmp_path_factory.mktemp("spoiled"))
    data = bytearray(path.read_bytes())
    for where, cut, insert in edits:
        i = int(where * len(data))
        data[i:i + cut] = insert
    path.write_bytes(bytes(data))
    out = path.parent / "out"
    code = main(["run", str(path), "--out", str(out), "--quiet", "--set", "algorithm.max_iter=2"])
    err = capfd.readouterr().err
    assert "Traceback" not in err and code in (0, 1, 2), (code, err[:500])
    if code == 2:
        lines = err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("lab: ") and len(lines[0]) < 2000, err[:500]
