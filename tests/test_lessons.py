"""Every lesson validates and runs a few iterates headless, so that no lesson silently rots."""

import pytest

from lab.lessons import all_lessons
from lab.runs.runner import run_lesson

LESSONS = all_lessons()


def test_lesson_ids_are_unique_and_have_narratives():
    ids = [lesson.id for lesson in LESSONS]
    assert len(ids) == len(set(ids)) >= 5
    for lesson in LESSONS:
        assert lesson.narrative.startswith("# ") and "Try this" in lesson.narrative, lesson.id


@pytest.mark.parametrize("lesson", LESSONS, ids=lambda lesson: lesson.id)
def test_lesson_runs_a_few_iterates(lesson, tmp_path):
    config = lesson.experiment_config({"algorithm.max_iter": 3, **lesson.fast})
    result = run_lesson(lesson.id, config, tmp_path, show_progress=False)
    assert 1 <= result.summary["iterations"] <= 3
    assert (tmp_path / "run.rrd").exists() and (tmp_path / "summary.json").exists()


@pytest.mark.parametrize("lesson", LESSONS, ids=lambda lesson: lesson.id)
def test_controls_are_config_fields_within_their_bounds(lesson):
    """Each end of a control's range is a value the config accepts (for a list: every entry at that end)."""
    config = lesson.experiment_config()
    for control in lesson.controls:
        node = config
        for part in control.key.split("."):
            node = getattr(node, part)
        for bound in (control.min, control.max):
            if bound is None:
                continue
            if isinstance(node, list):
                value = [type(node[0])(bound)] * len(node)
                if control.key == "actions":
                    continue  # the actions text box has no range
            else:
                value = type(node)(bound)
            lesson.experiment_config({control.key: value})  # raises ConfigError if out of the field's bounds
