"""The lab from Python (lab/api.py): the README's example run as written, a result read back equal to the
run's files, the settings' spellings, and a bad setting refused with `lab run`'s message."""

import re
from pathlib import Path

import numpy as np
import pytest

import lab
from lab.spec.config import ConfigError

README = Path(__file__).resolve().parent.parent / "README.md"


def readme_example() -> str:
    section = README.read_text().split("### From Python", 1)[1]
    return re.search(r"```python\n(.*?)```", section, re.S).group(1)


def test_the_readmes_example_runs_and_says_what_its_comments_say(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    exec(compile(readme_example(), "README.md", "exec"), namespace)
    r = namespace["r"]
    first, second, lessons, sweep, shapes = capsys.readouterr().out.splitlines()[:5]
    assert first.startswith("True 148 -493.48") and r.converged and r.iterations == 148
    assert second.startswith("(231, 5)") and str(r.recording) == "runs/py-demo/run.rrd"
    assert namespace["pendulum"].name == "pendulum"
    assert lessons == "28 cleaning-robot-q-iteration"
    assert sweep.startswith("[1.25, 4.05") and sweep.endswith("runs/py-sweep/sweep.svg")
    assert shapes == "[(6, 2), (6, 2)]"
    s = namespace["s"]
    assert [row["gamma"] for row in s.rows] == [0.5, 0.9] and (tmp_path / "runs/py-sweep/sweep.csv").exists()
    alone = lab.run("cleaning-robot-q-iteration", gamma=0.9, out=tmp_path / "alone")  # a swept run is lab.run's
    np.testing.assert_array_equal(s.results[1].theta, alone.theta)


def test_the_lessons_package_called_lists_the_lessons_as_lab_lessons_says():
    import lab.lessons

    listed = lab.lessons()
    files = sorted(lab.lessons.LESSONS_DIR.glob("[0-9]*-*.toml"))  # the course's order is the files' numbers
    assert [lesson.id for lesson in listed] == [f.stem.split("-", 1)[1] for f in files] and len(listed) == 28
    assert [lesson.number for lesson in listed] == sorted(lesson.number for lesson in listed)
    assert lab.lessons.resolve("pendulum-lspi").id == "pendulum-lspi"  # still the package


def test_a_result_is_the_runs_files_and_the_settings_spellings_agree(tmp_path):
    a = lab.run("cleaning-robot-q-iteration", {"gamma": 0.5}, out=tmp_path / "a")
    b = lab.run("cleaning-robot-q-iteration", gamma=0.5, out=tmp_path / "b")
    c = lab.run("cleaning-robot-q-iteration", algorithm__tol=10.0, gamma=0.5, out=tmp_path / "c")
    np.testing.assert_array_equal(a.theta, np.load(tmp_path / "a" / "params.npz")["theta"])
    np.testing.assert_array_equal(a.theta, b.theta)
    assert a.summary["config"]["gamma"] == 0.5 and c.summary["config"]["algorithm"]["tol"] == 10.0
    assert c.iterations < a.iterations  # a looser tolerance stops sooner
    assert lab.load_result(tmp_path / "a").history == a.history


def test_a_bad_setting_or_plant_is_refused_in_words():
    with pytest.raises(ConfigError, match=r"gamma: Input should be less than or equal to 1 \(got 2.0\)"):
        lab.run("pendulum-fuzzy-q-iteration", gamma=2.0)
    with pytest.raises(ValueError, match=r"no plant 'pendulm'; the plants: .*pendulum"):
        lab.plant("pendulm")
    with pytest.raises(ConfigError, match=r"gamma.*\(in the combination gamma=2\)"):
        lab.sweep("cleaning-robot-q-iteration", {"gamma": [0.5, 2]})
