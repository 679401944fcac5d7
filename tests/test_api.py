"""The lab from Python (lab/api.py): the README's example run as written, a result read back equal to the
run's files, the settings' spellings, and a bad setting refused with `lab run`'s message."""

import re
from pathlib import Path

import numpy as np
import pytest

import lab
from lab.config import ConfigError

README = Path(__file__).resolve().parent.parent / "README.md"


def readme_example() -> str:
    section = README.read_text().split("### From Python", 1)[1]
    return re.search(r"```python\n(.*?)```", section, re.S).group(1)


def test_the_readmes_example_runs_and_says_what_its_comments_say(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    exec(compile(readme_example(), "README.md", "exec"), namespace)
    r = namespace["r"]
    first, second = capsys.readouterr().out.splitlines()[:2]
    assert first.startswith("True 148 -493.48") and r.converged and r.iterations == 148
    assert second.startswith("(231, 5)") and str(r.recording) == "runs/py-demo/run.rrd"
    assert namespace["pendulum"].name == "pendulum"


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
