"""CONTRIBUTING.md's example, run as written: its python blocks in order in one namespace, its lesson (the toml
block) and narrative (the markdown block) saved as the files it names, so that the guide cannot go stale. The
narrative's Try this names a control of the lesson by its label, as the lessons' own must."""

import re
from pathlib import Path

import pytest

from lab import systems
from lab.lessons import load
from lab.spec import registry
from lab.ui.panels.controls import LABELS

GUIDE = Path(__file__).resolve().parent.parent / "CONTRIBUTING.md"
BLOCK = re.compile(r"^```(\w+)\n(.*?)^```", re.S | re.M)


def blocks(kind: str) -> list[str]:
    return [body for lang, body in BLOCK.findall(GUIDE.read_text()) if lang == kind]


@pytest.fixture
def folder(tmp_path):
    yield tmp_path
    if "chain_value_iteration" in registry.ALGORITHMS:
        registry.ALGORITHMS.remove("chain_value_iteration")
    if "toy_chain" in systems.PLANTS:
        systems.PLANTS.remove("toy_chain")


def test_the_guides_example_runs_as_written(folder):
    (lesson,), (narrative,) = blocks("toml"), blocks("markdown")
    (folder / "90-toy-chain.toml").write_text(lesson)
    (folder / "90-toy-chain.md").write_text(narrative)
    code = blocks("python")
    assert len(code) == 3, "the plant and the algorithm, their registration, the run"
    namespace: dict = {"folder": folder}
    for body in code:
        exec(compile(body, str(GUIDE), "exec"), namespace)  # its asserts are the example's answers
    assert (folder / "run" / "run.rrd").stat().st_size > 0
    page = load(folder / "90-toy-chain.toml")
    labels = {c.label or LABELS.get(c.key, c.key) for c in page.controls}
    assert set(re.findall(r"\*(.+?)\*", narrative.split("**Try this**")[1])) <= labels
