"""The outcomes the lessons' "Try this" lists state, checked (the seed-robustness claims are in test_seeds.py, the
exact reference's in test_exact.py, the grid study's in test_study.py)."""

import re

import numpy as np
import pytest
from conftest import run_to_end

from lab.experiments import make_experiment
from lab.grading.assignment import all_assignments
from lab.lessons import all_lessons, resolve
from lab.spec.config import field_paths

FUZZY = "pendulum-fuzzy-q-iteration"


def fuzzy_run(**overrides):
    exp = make_experiment(resolve(FUZZY).experiment_config(overrides))
    its = run_to_end(exp)
    return its, exp.evaluate(its[-1].theta)


def test_rosenbrock_interpolation_and_rbfs_improve_then_overfit_and_tabular_only_worsens():
    mse = {}
    for n in (6, 10, 20):
        exp = make_experiment(resolve("rosenbrock-approximation").experiment_config({"approximator.grid": [n, n]}))
        mse[n] = {it.label: it.delta for it in exp.iterates()}
    for kind in ("interpolation", "rbf"):
        assert mse[10][kind] < mse[6][kind] < mse[20][kind], (kind, mse)
    assert mse[6]["tabular"] < mse[10]["tabular"] < mse[20]["tabular"]


@pytest.mark.slow
def test_fuzzy_q_iteration_gamma_and_grid_as_the_lesson_says():
    """γ = 0.975: about 550 sweeps and no swing-up; γ = 0.99: a swing-up after about 1100 sweeps (668 at 0.98);
    11 × 7: no swing-up; δ falls at least by γ per sweep in the tail (measured: a little faster)."""
    default, ro = fuzzy_run()
    assert ro.success
    short, ro = fuzzy_run(gamma=0.975)
    assert 500 <= len(short) <= 600 and not ro.success
    long, ro = fuzzy_run(gamma=0.99)
    assert ro.success and 1050 <= len(long) <= 1150 and len(default) == 668
    _, ro = fuzzy_run(**{"approximator.grid": [11, 7]})
    assert not ro.success
    deltas = np.array([it.delta for it in default[-200:]])
    slope = np.polyfit(np.arange(len(deltas)), np.log10(deltas), 1)[0]
    assert slope < np.log10(0.98) and slope == pytest.approx(-0.0097, abs=0.0003)


# -- every setting a narrative or a hand-out tells the student to change is a control of its page -------------
MATH = re.compile(r"\$\$.*?\$\$|\$[^$\n]*\$", re.S)
ITALIC = re.compile(r"(?<![*\w\\])\*((?:[^*\n\\]|\\\*)+)\*(?!\*)")  # *label*, with Q\* inside
DOTTED_KEY = re.compile(r"`([a-z_]+\.[a-z_.]+)`")


def page_names(lesson) -> set[str]:
    """What the page calls each of the lesson's controls: its label, and its key (in the control's help text)."""
    return {name for c in lesson.controls for name in (c.key, control_label(c))}


def control_label(control) -> str:
    from lab.ui.panels.controls import LABELS

    return control.label or LABELS.get(control.key, control.key.split(".")[-1])


@pytest.mark.parametrize("lesson", all_lessons(), ids=lambda lesson: lesson.id)
def test_every_control_is_labelled_in_words_not_by_its_config_key(lesson):
    from lab.ui.panels.controls import PLAIN_WORDS

    bare = [(c.key, control_label(c)) for c in lesson.controls
            if control_label(c) in (c.key, c.key.split(".")[-1]) and control_label(c) not in PLAIN_WORDS]
    assert not bare, f"{lesson.id}: controls labelled by their config key (label them in words, with a unit): {bare}"


def try_this(text: str) -> str:
    """A narrative's Try this list, without its math: its italics name controls."""
    return MATH.sub("", text.split("**Try this**", 1)[1]) if "**Try this**" in text else ""


@pytest.mark.parametrize("lesson", all_lessons(), ids=lambda lesson: lesson.id)
def test_every_setting_a_lessons_try_this_names_is_a_control_of_its_page(lesson):
    keys = {k for k in DOTTED_KEY.findall(MATH.sub("", lesson.narrative)) if k in field_paths()}
    named = {n.replace("\\*", "*") for n in ITALIC.findall(try_this(lesson.narrative))} | keys
    missing = {n for n in named if n.strip() not in page_names(lesson) and n not in VIEW_WORDS}
    assert not missing, f"{lesson.id}: the narrative names {sorted(missing)}, which its page has no control for"


VIEW_WORDS = {"Exact reference", "V̂ coloured by |V̂ − V*|"}  # the page's panels and View choices, not controls


@pytest.mark.parametrize("assignment", all_assignments(), ids=lambda a: a.id)
def test_every_key_an_assignment_lets_the_student_set_is_a_control_of_its_lessons_page(assignment):
    for task in assignment.tasks:
        lesson = assignment.lesson_of(task)
        keys = {c.key for c in lesson.controls}
        told = set(task.allowed) | {k for k in DOTTED_KEY.findall(assignment.handout) if k in field_paths()}
        missing = sorted(k for k in told - set(task.set) if k not in keys)
        assert not missing, f"{assignment.id}/{task.id}: {missing} cannot be set on the lesson's page"
