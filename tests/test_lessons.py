"""Every lesson validates and runs a few iterates headless, so that no lesson silently rots."""

import pytest

from lab.experiment import Experiment
from lab.lessons import all_lessons
from lab.runner import run_lesson

LESSONS = all_lessons()


def test_lesson_ids_are_unique_and_have_narratives():
    ids = [lesson.id for lesson in LESSONS]
    assert len(ids) == len(set(ids)) >= 5
    for lesson in LESSONS:
        assert lesson.narrative.startswith("# ") and "Try this" in lesson.narrative, lesson.id


@pytest.mark.parametrize("lesson", LESSONS, ids=lambda lesson: lesson.id)
def test_lesson_runs_a_few_iterates(lesson, tmp_path):
    config = lesson.experiment_config({"algorithm.max_iter": 3})
    result = run_lesson(lesson.id, config, tmp_path, show_progress=False)
    assert 1 <= result.summary["iterations"] <= 3
    assert (tmp_path / "run.rrd").exists() and (tmp_path / "summary.json").exists()


@pytest.mark.parametrize("lesson", LESSONS, ids=lambda lesson: lesson.id)
def test_controls_are_config_fields_within_their_bounds(lesson):
    exp = Experiment(lesson.experiment_config())
    assert exp.config.system == lesson.config["system"]
    for control in lesson.controls:
        for bound in (control.min, control.max):
            if bound is not None and control.key not in ("approximator.grid", "actions", "reward.q"):
                lesson.experiment_config({control.key: int(bound) if float(bound).is_integer() and
                                          control.key in ("samples", "seed", "approximator.k", "approximator.hidden")
                                          else bound})
