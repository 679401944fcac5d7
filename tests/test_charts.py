"""The lab's SVG charts, without a browser: tick labels, axis ranges, what is drawn, matrices for reading."""

import re

import numpy as np
import pytest

from lab.charts import svg
from lab.ui.plots import Redraw


def yticks(chart: svg.Chart) -> list[str]:
    return re.findall(r'class="ytick"[^>]*>([^<]*)<', chart.svg())


@pytest.mark.parametrize("values, expected", [
    (np.linspace(-2300, -1700, 12), ["−2.4k", "−2.2k", "−2.0k", "−1.8k", "−1.6k"]),
    (np.linspace(0, 6e-4, 12), ["0", "2e-4", "4e-4", "6e-4"]),
    (np.linspace(-0.15, 0.15, 12), ["−0.2", "−0.1", "0", "0.1", "0.2"]),
    (np.linspace(1e5, 3e6, 12), ["0", "1M", "2M", "3M"]),
    (np.linspace(-4e24, -1e24, 12), ["−4e24", "−3e24", "−2e24", "−1e24"]),
])
def test_linear_ticks_keep_signs_and_short_forms(values, expected):
    assert yticks(svg.Chart(lines=[svg.Line(np.arange(12.0), values)])) == expected


def test_a_diverged_value_is_marked_off_the_scale_and_the_rest_keeps_the_axis():
    """The aircraft's Riccati iterates: K₀ = 0 does not stabilize (return −3.6e24), the rest converge to −55.8."""
    returns = np.array([-3.62e24, -493.5, -163.1, -115.9, -84.6, -68.4, -60.8, -57.2, -56.1, -55.87, -55.83])
    chart = svg.Chart(lines=[svg.Line(np.arange(11.0), returns, label="return")], ylabel="return")
    text = chart.svg()
    assert chart.ylim == (-500.0, 0.0) and yticks(chart)[0] == "−500"
    assert all(len(t) <= 5 for t in yticks(chart))
    assert text.count('class="off-scale"') == 1 and "1 value off the scale, down to −3.6e24" in text
    points = re.search(r"<polyline points=\"([^\"]*)\"", text).group(1).split()
    assert len(points) == 10  # the line runs through the ten values on the scale only
    falls = np.r_[np.full(30, 1.03), 1.03 + 1e-9, np.linspace(0.01, 0.9, 20)]  # NFQ's episode costs: many the same
    for y in (np.geomspace(1e4, 10.0, 40), np.array([1500, 30, 2, 1, 1, 0, 0, 0.0]), np.full(5, -55.8), falls):
        assert 'class="off-scale"' not in svg.Chart(lines=[svg.Line(np.arange(len(y), dtype=float), y)]).svg()


def test_a_log_axis_labels_its_decades_and_leaves_out_what_it_cannot_draw():
    chart = svg.Chart(lines=[svg.Line(np.arange(5.0), np.array([1e2, 1e-3, 1e-10, 0.0, -1.0]))], log_y=True)
    assert yticks(chart) == ["1e-10", "1e-8", "1e-6", "1e-4", "0.01", "1", "100"]
    assert chart.xlim == (0.0, 2.0)  # the points ≤ 0 do not stretch the x axis
    empty = svg.Chart(lines=[svg.Line(np.arange(3.0), np.zeros(3))], log_y=True, empty_text="nothing > 0")
    assert 'class="empty"' in empty.svg() and "nothing &gt; 0" in empty.svg()


def test_a_lone_point_is_drawn_as_a_dot_and_a_series_as_a_line():
    one = svg.Chart(lines=[svg.Line(np.array([3.0]), np.array([-5.0]), "#c0392b")]).svg()
    assert '<circle cx=' in one and "polyline" not in one and 'fill="#c0392b"' in one
    many = svg.Chart(lines=[svg.Line(np.arange(200.0), np.sin(np.arange(200.0)), "#c0392b")]).svg()
    assert many.count("<polyline") == 1 and "<circle" not in many


def test_matrices_drop_solver_noise_and_wide_ones_become_heat_maps():
    table = svg.matrix_table(np.array([[1.0, 1e-17], [-2.5, 3e5]]), "m", "M", ["a", "b"], ["x", "y"])
    cells = re.findall(r"<td>([^<]*)</td>", table)
    assert cells == ["1", "0", "−2.5", "3e5"]
    wide = svg.matrix_table(np.diag(np.arange(1.0, 13.0)) - 6.0, "P", "P", [f"s{i}" for i in range(12)],
                            [f"s{i}" for i in range(12)])
    assert 'class="heat-map"' in wide and "<details>" in wide
    fills = re.findall(r'fill="rgb\((\d+), (\d+), (\d+)\)"><title>s0, s1: ', wide)
    assert fills == [("0", "0", "255")]  # −6, the most negative entry: full blue
    assert re.findall(r'fill="rgb\((\d+), (\d+), (\d+)\)"><title>s11, s11: ', wide) == [("255", "0", "0")]  # +6: red


def test_charts_redraw_a_live_run_at_most_five_times_a_second_and_its_end_at_once():
    class FakeRun:
        history, stopped = [], False

    run, redraw = FakeRun(), Redraw()
    assert redraw.due(run)  # a new run: at once
    run.history = [{}]
    assert not redraw.due(run)  # grew within CHART_PERIOD_S
    run.stopped = True
    assert redraw.due(run) and not redraw.due(run)  # the end at once, then nothing new


def test_a_pinned_run_shares_the_axis_each_series_through_its_own_points_within_its_own_range():
    from lab.ui.plots import aligned

    x, current, pinned = aligned([(1, 1.0), (3, 3.0)], [(2, 20.0), (4, 40.0)])
    assert x.tolist() == [1, 2, 3, 4]
    assert current[:3].tolist() == [1.0, 2.0, 3.0] and np.isnan(current[3])
    assert np.isnan(pinned[0]) and pinned[1:].tolist() == [20.0, 30.0, 40.0]
    x, current, pinned = aligned([(1, 5.0)], [])
    assert x.tolist() == [1] and current.tolist() == [5.0] and np.isnan(pinned).all()


@pytest.mark.parametrize("gammas", [(0.98,), (0.95, 0.98, 0.999), (0.9, 1.0)])
def test_the_teachers_class_plot_never_offers_a_discount_above_one(gammas):
    from types import SimpleNamespace

    from lab.ui.console import TeacherConsole

    stub = SimpleNamespace(classroom=SimpleNamespace(preset=None))
    results = [{"lesson": "pendulum-fuzzy-q-iteration", "gamma": g, "return": -100 * g, "success": True,
                "name": f"student {i}"} for i, g in enumerate(gammas)]
    ticks = re.findall(r'class="xtick"[^>]*>([^<]*)<', TeacherConsole.class_plot(stub, results))
    assert ticks and all(float(t) <= 1 for t in ticks), ticks
    assert TeacherConsole.class_plot(stub, results).count('class="marker"') == len(gammas)

