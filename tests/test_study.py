"""The curse-of-dimensionality study: its sizes follow m·N^d·2^d, the quadrotor's rows are computed from the measured
rate, and the LQR row needs no grid — as the lesson says."""

import json

import pytest

from lab.algorithms import grid_cost
from lab.lessons import resolve
from lab.runs.runner import run_lesson
from lab.systems import PLANTS


def test_a_measured_grid_holds_what_the_formula_says():
    row = grid_cost.measure(PLANTS["acrobot"](), 5)
    assert row["points"] == 5**4 and row["actions"] == 3 and row["weights_per_row"] == 16
    weights = 3 * 5**4 * 16
    rows = 3 * 5**4  # Φ′'s weights (12 bytes each), its row pointers (4 bytes), R and two θ (8 bytes a value each)
    assert row["memory_mb"] * 2**20 == pytest.approx(weights * grid_cost.ENTRY_BYTES + 4 * (rows + 1) + 3 * 8 * rows,
                                                     abs=8)
    computed = grid_cost.extrapolate(4, 3, 5, 1e-9)
    assert computed["memory_mb"] == pytest.approx(weights * grid_cost.ENTRY_BYTES / 2**20)
    assert computed["sweep_ms"] == pytest.approx(weights * 1e-6)


@pytest.mark.slow
def test_the_lesson_measures_computes_and_compares_with_lqr_as_its_narrative_says(tmp_path):
    lesson = resolve("curse-of-dimensionality")
    run_lesson(lesson.id, lesson.experiment_config(), tmp_path, show_progress=False)
    rows = {h["label"]: h for h in json.loads((tmp_path / "summary.json").read_text())["history"]}
    assert rows["pendulum 33^2"]["memory_mb"] == pytest.approx(0.24, abs=0.01)
    assert rows["cartpole 17^4"]["memory_mb"] == pytest.approx(52.6, abs=0.1) == rows["acrobot 17^4"]["memory_mb"]
    assert "cartpole 21^4" not in rows and "cartpole 33^4" not in rows  # over max_points (100 000): not built
    assert grid_cost.extrapolate(4, 3, 33, 0)["memory_mb"] == pytest.approx(650, rel=0.01)  # "would hold 650 MiB"
    quad3, quad5 = rows["quadrotor 3^12 (computed)"], rows["quadrotor 5^12 (computed)"]
    assert quad3["actions"] == 81 and not quad3["measured"]
    assert 1.9e6 < quad3["memory_mb"] < 2.1e6 and 0.9e9 < quad5["memory_mb"] < 1.0e9
    measured = [r["sweep_ms"] for r in rows.values() if r["measured"] and r.get("points")]
    assert quad3["sweep_ms"] > 1000 * max(measured) and quad3["sweep_ms"] > 60_000  # minutes per sweep
    lqr = rows["quadrotor LQR (Riccati, no grid)"]
    assert lqr["points"] == 0 and lqr["memory_mb"] * 2**20 == 12 * 12 * 8 and lqr["sweep_ms"] < 1000


@pytest.mark.slow
def test_raising_max_points_builds_the_4d_grids_of_21_points_per_axis_and_not_33(tmp_path):
    lesson = resolve("curse-of-dimensionality")
    run_lesson(lesson.id, lesson.experiment_config({"study.max_points": 500_000}), tmp_path, show_progress=False)
    rows = {h["label"]: h for h in json.loads((tmp_path / "summary.json").read_text())["history"]}
    assert rows["acrobot 21^4"]["points"] == 194_481 and 110 < rows["acrobot 21^4"]["memory_mb"] < 130
    assert "acrobot 33^4" not in rows and "cartpole 33^4" not in rows
