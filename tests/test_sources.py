"""The course material's published numbers beside the lab's (lab/spec/sources.py): each lesson's [[source]] entries
are held against a real run of the lesson, and the comparison's machinery is checked on small summaries."""

import json

import numpy as np
import pytest

from lab.lessons import all_lessons, resolve
from lab.runs.runner import run_lesson
from lab.spec.config import ConfigError
from lab.spec.sources import SourceEntry, compare, difference
from lab.spec.sources import resolve as resolve_path
from lab.systems.scalar import Scalar
from lab.ui.panels import source as panel

SUMMARY = {
    "config": {"gamma": 0.9, "approximator": {"grid": [41, 21]}},
    "iterations": 3,
    "history": [{"k": 1, "delta": 5.0, "label": "a"}, {"k": 2, "delta": 0.9, "label": "rbf"},
                {"k": 3, "delta": 0.5, "label": "b"}],
    "lqr": {"P": [[1.0, 2.0], [2.0, 5.0]]},
    "iterates": {"2": {"W_u": [[1.0, 2.0]]}},
}


def entry(**kw) -> SourceEntry:
    return SourceEntry(**{"quantity": "q", "published": 1.0, "cite": "somewhere", **kw})


def test_paths_read_names_indices_slices_and_the_first_item_that_passes_a_test():
    assert resolve_path(SUMMARY, "iterations") == 3
    assert resolve_path(SUMMARY, "history[-1].delta") == 0.5
    assert resolve_path(SUMMARY, "history[delta<=1].k") == 2  # the first at or under 1, not the last
    assert resolve_path(SUMMARY, "history[delta<0.1].k") is None  # none passes: the run has no such value
    assert resolve_path(SUMMARY, "history[label=rbf].k") == 2
    assert resolve_path(SUMMARY, "history[0:2]") == SUMMARY["history"][:2]
    assert resolve_path(SUMMARY, "lqr.P[1][0]") == 2.0
    assert resolve_path(SUMMARY, "iterates.2.W_u") == [[1.0, 2.0]]
    assert resolve_path(SUMMARY, "lqr.nothing") is None and resolve_path(SUMMARY, "history[9].k") is None


def test_a_path_that_cannot_be_read_is_refused_when_the_lesson_is_read():
    with pytest.raises(ValueError, match="not an index"):
        entry(lab="history[delta~1].k")
    with pytest.raises(ValueError, match="compared with = only"):
        entry(lab="history[label<rbf].k")


def test_differences_are_signed_for_numbers_and_the_largest_entry_for_arrays():
    assert difference(161, 160) == -1
    assert difference([[1, 2], [3, 4]], [[1, 2.5], [2, 4]]) == 1.0
    assert difference([1, None, 3], [1.5, 7, 3]) == 0.5  # an entry the source leaves empty is not compared
    assert difference("not stabilized", None) is None and difference([1, 2], [1, 2, 3]) is None


def test_compare_says_whether_the_run_agrees_and_which_of_the_sources_settings_it_changed():
    rows = compare([entry(published=1.0, lab="history[delta<=1].k", tolerance=0.5,
                          setting={"gamma": 0.98, "approximator.grid": [41, 21]}),
                    entry(published=[[1.0, 2.0], [2.0, 5.00004]], lab="lqr.P", tolerance=5e-5),
                    entry(published="not given", lab="iterations")], SUMMARY)
    assert rows[0]["lab"] == 2 and rows[0]["difference"] == 1 and rows[0]["agrees"] is False
    assert rows[0]["setting_differs"] == ["gamma = 0.9 (source: 0.98)"]  # the grid is the source's
    assert rows[1]["agrees"] is True and rows[1]["difference"] == pytest.approx(4e-5)
    assert rows[2]["lab"] == 3 and rows[2]["agrees"] is None
    assert set(rows[0]) >= {"quantity", "published", "lab", "unit", "note"}  # DESIGN.md's source block


def test_the_tables_show_published_values_before_the_run_ends_and_the_difference_after():
    entries = [entry(quantity="P", published=[[1.0, 2.0], [2.0, 5.0]], lab="lqr.P", tolerance=1e-9),
               entry(quantity="stop", published=161, lab="iterations", note="a note")]
    before = panel.run_table(entries, None)
    assert before.count("when the run ends") == 2 and "2 × 2 matrix" in before and "161" in before
    after = panel.run_table(entries, compare(entries, SUMMARY))
    assert "max |Δ| = 0 ✓" in after and "Δ = −158" in after and "a note" in after and "both in full" in after
    lesson = panel.lesson_panel(entries, SUMMARY["config"])
    assert 'id="source-panel"' in lesson and "<td>5</td>" in lesson and "somewhere" in lesson


def test_every_lessons_source_entries_name_a_quantity_and_where_it_is_published():
    with_sources = [lesson for lesson in all_lessons() if lesson.source]
    assert {lesson.id for lesson in with_sources} >= {
        "cleaning-robot-q-iteration", "rosenbrock-approximation", "pendulum-fuzzy-q-iteration", "pendulum-lspi",
        "scalar-lqr-discount", "aircraft-riccati", "aircraft-hdp", "curse-of-dimensionality",
        "wheeled-pendulum-lqr-optsf-nfq"}
    for lesson in with_sources:
        for e in lesson.source:
            assert e.cite and e.quantity, (lesson.id, e)
            # a value the run has is held within a tolerance, or the entry says why it is not
            assert e.lab is None or e.tolerance is not None or e.note, (lesson.id, e.quantity)


def test_a_lesson_file_with_a_bad_source_entry_is_refused_with_its_field(tmp_path):
    from lab.lessons import load

    text = resolve("scalar-lqr-discount").path.read_text().replace('lab = "lqr.stabilizing_discount"',
                                                                    'lab = "lqr[gamma<>1]"')
    (tmp_path / "06-broken.toml").write_text(text)
    with pytest.raises(ConfigError, match=r"06-broken.toml: source\[0\]\.lab: \[gamma<>1\] is not an index"):
        load(tmp_path / "06-broken.toml")


def test_the_scalar_plants_stabilizing_discount_is_where_python_controls_discounted_gain_loses_the_plant():
    """γ* = 5/18 in closed form; numerically, the discounted LQR (√γ A, √γ B) of python-control stabilizes
    (|a − b k*| < 1) just above γ* and not just below."""
    control = pytest.importorskip("control")
    plant = Scalar()
    gamma_star = plant.stabilizing_discount()
    assert gamma_star == pytest.approx(5 / 18, abs=1e-15)

    def closed_loop(gamma: float) -> float:
        K, _, _ = control.dlqr(np.sqrt(gamma) * plant.A, np.sqrt(gamma) * plant.B, np.eye(1), np.eye(1))
        return abs(plant.a - plant.b * K[0, 0])

    assert closed_loop(gamma_star) == pytest.approx(1.0, abs=1e-9)
    assert closed_loop(gamma_star + 1e-3) < 1 < closed_loop(gamma_star - 1e-3)


FAST = ["cleaning-robot-q-iteration", "rosenbrock-approximation", "pendulum-fuzzy-q-iteration", "pendulum-lspi",
        "scalar-lqr-discount", "aircraft-riccati", "aircraft-hdp"]


@pytest.mark.parametrize("lesson_id", FAST)
def test_the_lessons_default_run_agrees_with_every_number_it_cites(lesson_id, tmp_path):
    lesson = resolve(lesson_id)
    run_lesson(lesson.id, lesson.experiment_config(), tmp_path, show_progress=False, source=tuple(lesson.source))
    rows = json.loads((tmp_path / "summary.json").read_text())["source"]
    assert len(rows) == len(lesson.source)
    for row in rows:
        assert row["lab"] is not None, f"{lesson_id}: the run has no value for {row['quantity']!r}"
        assert row["setting_differs"] == [], (lesson_id, row["quantity"])  # the default is the source's experiment
        if row["tolerance"] is not None:
            assert row["agrees"], (lesson_id, row["quantity"], row["published"], row["lab"])


def test_the_rosenbrock_medians_keep_the_sources_order_and_normalized_rbfs_reverse_it(tmp_path):
    lesson = resolve("rosenbrock-approximation")
    medians = {}
    for normalized in (False, True):
        out = tmp_path / str(normalized)
        run_lesson(lesson.id, lesson.experiment_config({"approximator.normalized": normalized,
                                                        "algorithm.compare": ["interpolation", "rbf"]}),
                   out, show_progress=False)
        history = json.loads((out / "summary.json").read_text())["history"]
        medians[normalized] = {h["label"]: h["median_validation_mse"] for h in history}
        assert all(h["draws"] == 20 and h["min_validation_mse"] <= h["median_validation_mse"]
                   <= h["max_validation_mse"] for h in history)
    assert medians[False]["interpolation"] < medians[False]["rbf"]  # the source's order: 4175 < 5399
    assert medians[True]["rbf"] < medians[True]["interpolation"]  # normalized RBFs: the other way round
    assert medians[True]["interpolation"] == medians[False]["interpolation"]  # the same 20 draws


@pytest.mark.slow
def test_the_curse_lessons_14_dimensional_row_is_the_sources_six_billion(tmp_path):
    lesson = resolve("curse-of-dimensionality")
    run_lesson(lesson.id, lesson.experiment_config(), tmp_path, show_progress=False, source=tuple(lesson.source))
    summary = json.loads((tmp_path / "summary.json").read_text())
    rows = summary["source"]
    assert rows[0]["lab"] == 5**14 and rows[0]["agrees"]
    quad5 = next(h for h in summary["history"] if h["label"] == "quadrotor 5^12 (computed)")
    assert rows[1]["lab"] == pytest.approx(quad5["sweep_ms"] * 25 * 4, rel=1e-9)  # 5² more points, 2² more weights


def test_a_star_reads_a_tables_column_and_one_sided_entries_are_disagreements():
    summary = {"cost_table": [{"J": 1.0}, {"J": None}, {"J": 3.0}]}
    assert resolve_path(summary, "cost_table[*].J") == [1.0, None, 3.0]
    rows = compare([entry(published=[1.0, 2.0, "—"], lab="cost_table[*].J", tolerance=0.1)], summary)
    assert rows[0]["difference"] == 0 and rows[0]["one_sided"] == [1, 2] and rows[0]["agrees"] is False
    assert "entries 2, 3: a value on one side only" in panel.run_table([entry(published=[1.0, 2.0, "—"])], rows)
