"""`lab sweep`: the cross product of settings, one recorded run each, in parallel, the same as `lab run` for each."""

import csv
import json
import subprocess
import sys

import pytest

from lab.compute.sweep import split_values
from lab.lessons import resolve
from lab.runs.runner import run_lesson

pytestmark = pytest.mark.slow


def lab(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "lab", *args], capture_output=True, text=True, timeout=600, cwd=cwd)


def test_values_split_at_top_level_commas():
    assert split_values("0.9, 0.95,0.99") == ["0.9", "0.95", "0.99"]
    assert split_values("[11,7],[41,21]") == ["[11,7]", "[41,21]"]


def test_a_sweep_runs_the_cross_product_and_each_run_is_what_lab_run_gives(tmp_path):
    out = tmp_path / "sweep"
    r = lab("sweep", "pendulum-fuzzy-q-iteration", "--set", "gamma=0.9,0.95", "--set",
            "approximator.grid=[11,7],[21,11]", "--set", "evaluation.duration_s=2", "--out", str(out), "--quiet")
    assert r.returncode == 0, r.stderr
    with open(out / "sweep.csv") as f:
        rows = list(csv.DictReader(f))
    assert [(row["gamma"], row["approximator.grid"]) for row in rows] == [
        ("0.9", "[11, 7]"), ("0.9", "[21, 11]"), ("0.95", "[11, 7]"), ("0.95", "[21, 11]")]
    lesson = resolve("pendulum-fuzzy-q-iteration")
    for row in rows:
        summary = json.loads((out / row["folder"] / "summary.json").read_text())
        assert summary["config"]["gamma"] == float(row["gamma"]) and summary["converged"]
        assert int(row["iterations"]) == summary["iterations"]
        assert sorted(p.name for p in (out / row["folder"]).iterdir()) == ["params.npz", "run.rrd", "summary.json"]
    # the first run again with `lab run`'s code: the same iterations and return (same seed, same result)
    alone = run_lesson(lesson.id, lesson.experiment_config({"gamma": 0.9, "approximator.grid": [11, 7],
                                                            "evaluation.duration_s": 2}), tmp_path / "alone",
                       show_progress=False).summary
    assert alone["iterations"] == int(rows[0]["iterations"])
    assert f"{alone['evaluation']['return']:.6g}" == rows[0]["return"]
    svg = (out / "sweep.svg").read_text()
    assert svg.count('class="series"') == 2, "one line per value of the second key"


def test_a_bad_value_or_a_huge_sweep_is_refused_before_anything_runs(tmp_path):
    r = lab("sweep", "pendulum-fuzzy-q-iteration", "--set", "gamma=0.9,2", "--out", str(tmp_path / "a"))
    assert r.returncode == 2 and "gamma" in r.stderr and "in the combination gamma=2" in r.stderr
    assert not (tmp_path / "a").exists()
    many = ",".join(str(0.5 + i / 1000) for i in range(300))
    r = lab("sweep", "pendulum-fuzzy-q-iteration", "--set", f"gamma={many}", "--out", str(tmp_path / "b"))
    assert r.returncode == 2 and "at most 256" in r.stderr
