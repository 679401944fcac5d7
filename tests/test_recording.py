"""Recordings are read back with Rerun's own reader: complete after a normal end, an exception and Ctrl-C."""

import json
import os
import re
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from lab.common.colors import action_colors, to_uint8
from lab.experiments.q import SWATCH_PX
from lab.lessons import resolve
from lab.runs.recording import read_blueprint, read_recording
from lab.runs.runner import run_lesson


def scalar_column(batches, timeline="iteration"):
    """(time, value) of a scalar series; durations come back in nanoseconds."""
    ks = np.concatenate([b.column(timeline).cast("int64").to_numpy() for b in batches])
    vs = np.concatenate([b.column("Scalars:scalars").flatten().to_numpy() for b in batches])
    order = np.argsort(ks, kind="stable")
    return ks[order], vs[order]


def test_recording_holds_one_delta_per_iterate_and_the_config(tmp_path):
    config = resolve("pendulum-fuzzy-q-iteration").experiment_config({"gamma": 0.9, "approximator.grid": [21, 11]})
    result = run_lesson("pendulum-fuzzy-q-iteration", config, tmp_path, show_progress=False)
    data = read_recording(tmp_path / "run.rrd")
    ks, deltas = scalar_column(data["/convergence/delta"])
    history = result.summary["history"]
    np.testing.assert_array_equal(ks, [h["k"] for h in history])
    np.testing.assert_allclose(deltas, [h["delta"] for h in history])
    props = data["/__properties/config"][0].to_pydict()
    assert props["gamma"] == [[0.9]]
    assert props["approximator.grid"] == [["[21, 11]"]]
    assert data["/__properties/versions"][0].to_pydict()["rerun-sdk"] == [["0.41.0"]]
    # surfaces and the final rollout are there too
    assert "/surfaces/V" in data and "/surfaces/policy" in data
    t, alpha = scalar_column(data["/rollout/signals/alpha"], timeline="sim_time")
    assert len(alpha) == 601 and alpha[0] == pytest.approx(-np.pi)


def views_of(blueprint: dict) -> dict[str, dict]:
    """View name → its blueprint entries (origin, kind, and the components logged under the view)."""
    out = {}
    for entity, row in blueprint.items():
        if "ViewBlueprint:display_name" in row:
            out[row["ViewBlueprint:display_name"]] = {**row, **{k: v for e, r in blueprint.items()
                                                                 if e.startswith(entity + "/") for k, v in r.items()}}
    return out


def test_recording_opens_readable_on_its_timeline_with_log_delta_image_axes_and_a_legend(tmp_path):
    config = resolve("pendulum-fuzzy-q-iteration").experiment_config({"gamma": 0.9, "approximator.grid": [21, 11]})
    result = run_lesson("pendulum-fuzzy-q-iteration", config, tmp_path, show_progress=False)
    data = read_recording(tmp_path / "run.rrd")
    ks, log_delta = scalar_column(data["/convergence/log10_delta"])
    history = {h["k"]: h["delta"] for h in result.summary["history"]}
    np.testing.assert_allclose(log_delta, np.log10([history[k] for k in ks]))
    assert log_delta[-1] < log_delta[0] - 3  # δ falls over decades: a log axis of its own shows it
    axes = {name: data["/surfaces/V/axes"][0].column(name).to_pylist() for name in ("Points2D:labels", "Points2D:positions")}
    labels = axes["Points2D:labels"][0]
    assert labels == ["alpha: -3.14 → 3.14 rad (left to right)", "alpha_dot: -47.1 → 47.1 rad/s (bottom to top)"]
    (_, below), (_, above) = axes["Points2D:positions"][0]
    assert below > 11 and above < 0  # under and over the 21 × 11 image, not on it
    legend = data["/surfaces/legend"][-1].column("TextDocument:text").to_pylist()[-1][0]
    assert "viridis" in legend and "#" not in legend  # colours as swatches, not hex codes
    names = data["/surfaces/policy_colours/names"][0].column("Points2D:labels").to_pylist()[0]
    assert names == ["u = -3 V", "u = -1 V", "u = 0 V", "u = 1 V", "u = 3 V"]
    strip = data["/surfaces/policy_colours"][0].column("Image:buffer").to_pylist()[0][0]
    cells = np.asarray(strip, np.uint8).reshape(-1, 5 * SWATCH_PX, 3)[0, SWATCH_PX // 2::SWATCH_PX]
    np.testing.assert_array_equal(cells, to_uint8(action_colors(np.array([-3, -1, 0, 1, 3.0]))))  # the map's colours
    # the final rollout as static charts against t (s): shown on whatever timeline the viewer is on
    chart = data["/rollout/chart/alpha"][0]
    t, alpha = scalar_column(data["/rollout/signals/alpha"], timeline="sim_time")
    np.testing.assert_allclose(chart.column("BarChart:values").to_pylist()[0][0]["buffer"], alpha)

    blueprint = read_blueprint(tmp_path / "run.rrd")
    assert blueprint["/time_panel"]["TimePanelBlueprint:timeline"] == "iteration"
    views = views_of(blueprint)
    assert views["log₁₀ δ per iteration"]["ViewBlueprint:space_origin"] == "/convergence/log10_delta"
    assert views["V = max_u Q"]["ViewBlueprint:space_origin"] == "/surfaces/V"
    assert views["legend"]["ViewBlueprint:class_identifier"] == "TextDocument"
    assert views["the greedy policy's colours"]["ViewBlueprint:space_origin"] == "/surfaces/policy_colours"
    plant = views["plant: the final rollout's path (red); it moves on sim_time"]
    assert plant["EyeControls3D:position"] == pytest.approx([0, -0.16, 0])
    path = np.asarray(data["/rollout/plant/path"][0].column("LineStrips3D:strips").to_pylist()[0][0])
    assert np.allclose(np.linalg.norm(path, axis=1), 0.042) and path[0, 2] == pytest.approx(-0.042)  # from hanging


def test_lqr_and_online_recordings_open_on_their_own_timelines(tmp_path):
    run_lesson("aircraft-riccati", resolve("aircraft-riccati").experiment_config(), tmp_path / "lqr", show_progress=False)
    lqr = read_blueprint(tmp_path / "lqr" / "run.rrd")
    assert lqr["/time_panel"]["TimePanelBlueprint:timeline"] == "iteration"
    assert views_of(lqr)["log₁₀ ‖P_j − P*‖_F"]["ViewBlueprint:space_origin"] == "/diagnostics/log10_error"
    ks, log_error = scalar_column(read_recording(tmp_path / "lqr" / "run.rrd")["/diagnostics/log10_error"])
    assert log_error[-1] < -7 < log_error[0]
    config = resolve("pendulum-q-learning").experiment_config({"algorithm.max_iter": 3})
    run_lesson("pendulum-q-learning", config, tmp_path / "online", show_progress=False)
    online = read_blueprint(tmp_path / "online" / "run.rrd")
    assert online["/time_panel"]["TimePanelBlueprint:timeline"] == "episode"


def test_recording_is_finalized_when_the_algorithm_raises(tmp_path, monkeypatch):
    from lab.experiments import base as experiment

    real = experiment.Experiment.iterates

    def failing(self):
        for it in real(self):
            if it.k == 5:
                raise RuntimeError("boom")
            yield it

    monkeypatch.setattr(experiment.Experiment, "iterates", failing)
    config = resolve("pendulum-fuzzy-q-iteration").experiment_config()
    with pytest.raises(RuntimeError, match="boom"):
        run_lesson("pendulum-fuzzy-q-iteration", config, tmp_path, show_progress=False)
    ks, _ = scalar_column(read_recording(tmp_path / "run.rrd")["/convergence/delta"])
    np.testing.assert_array_equal(ks, [1, 2, 3, 4])


@pytest.mark.slow
def test_sigint_mid_run_leaves_a_readable_file_with_the_iterates_so_far(tmp_path):
    out = tmp_path / "run"
    # A run that would take a minute: γ close to 1, tolerance 0 on a fine grid (within the run budget).
    cmd = [sys.executable, "-m", "lab", "run", "pendulum-fuzzy-q-iteration", "--out", str(out),
           "--set", "gamma=0.9999", "--set", "algorithm.tol=0", "--set", "algorithm.max_iter=100000",
           "--set", "approximator.grid=[201,101]"]
    proc = subprocess.Popen(cmd, stderr=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
                            env={**os.environ, "PYTHONUNBUFFERED": "1"})
    seen = 0
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:  # wait for the progress line to report a few iterates
        found = re.search(r": iteration (\d+)", proc.stderr.readline())
        if found:
            seen = int(found.group(1))
            if seen >= 3:
                break
    assert seen >= 3, "the run never reported progress"
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "interrupted after" in err and "Traceback" not in err
    ks, deltas = scalar_column(read_recording(out / "run.rrd")["/convergence/delta"])
    assert len(ks) >= seen and np.array_equal(ks, np.arange(1, len(ks) + 1))
    summary = json.loads((out / "summary.json").read_text())
    assert summary["interrupted"] and summary["iterations"] == len(ks)


def test_lqr_recording_holds_P_K_and_the_error_per_iterate(tmp_path):
    config = resolve("aircraft-riccati").experiment_config()
    result = run_lesson("aircraft-riccati", config, tmp_path, show_progress=False)
    data = read_recording(tmp_path / "run.rrd")
    history = result.summary["history"]
    ks, errors = scalar_column(data["/diagnostics/error"])
    np.testing.assert_array_equal(ks, [h["k"] for h in history])
    np.testing.assert_allclose(errors, [h["error"] for h in history])
    assert errors[-1] < 1e-7 < errors[0]
    for entity in ("/lqr/P", "/lqr/K", "/lqr/eigenvalues/closed_loop"):
        rows = sum(b.num_rows for b in data[entity])
        assert rows == len(history), entity
    batch = data["/lqr/K"][-1]
    tensor = batch.column("Tensor:data")[-1].as_py()[0]
    assert tensor["shape"] == [2, 5] and tensor["names"] == ["input", "state"]
    K = np.array(tensor["buffer"], float).reshape(2, 5)
    np.testing.assert_allclose(K, np.load(tmp_path / "params.npz")["K"], rtol=1e-9)
    assert "/lqr/region_of_attraction" not in data  # the aircraft has no input bounds: no region to draw


def test_pendulum_balance_recording_draws_the_region_of_attraction(tmp_path):
    config = resolve("pendulum-lqr-balance").experiment_config()
    result = run_lesson("pendulum-lqr-balance", config, tmp_path, show_progress=False)
    data = read_recording(tmp_path / "run.rrd")
    assert "/lqr/region_of_attraction" in data
    assert 0.05 < result.summary["lqr"]["region_of_attraction"]["fraction"] < 0.95


def test_the_lessons_need_a_handful_of_long_lived_blueprint_streams():
    """Each kind of default blueprint keeps one stream (2 native threads) for the life of a server: bounded."""
    from lab.experiments import make_experiment
    from lab.experiments.base import Q_LAYOUT
    from lab.experiments.lqr import LQR_LAYOUT
    from lab.experiments.q import Q_REFERENCE_LAYOUT
    from lab.experiments.study import StudyExperiment
    from lab.experiments.swing_up import SwingUpExperiment
    from lab.lessons import all_lessons
    from lab.runs.recording import blueprint_kind
    from lab.runs.runner import rollout_signals

    kinds = set()
    for lesson in all_lessons():
        config = lesson.experiment_config()
        timeline = "episode" if config.is_online else "iteration"
        exp = make_experiment(config)
        kinds.add(blueprint_kind(exp.layout, exp.system.recording_eye, timeline, rollout_signals(exp.system)))
    assert len(kinds) <= 20, [kind[1:] for kind in kinds]  # a layout, and a plant's signals for its rollout charts
    assert len({kind[:3] for kind in kinds}) <= 8
    assert (Q_LAYOUT, None, "iteration") in {kind[:3] for kind in kinds}  # plants without an eye of their own share one
    families = {Q_LAYOUT, Q_REFERENCE_LAYOUT, LQR_LAYOUT, StudyExperiment.layout, SwingUpExperiment.layout}
    assert {kind[0] for kind in kinds} <= families and len({kind[0] for kind in kinds}) >= 4  # the families' own


def test_only_a_pages_run_keeps_its_snapshots_and_records_their_theta(tmp_path):
    """A headless run has no timeline: no θ per snapshot (a grading run would pay for it); a page's run keeps them
    and the recording holds each one's θ, as the page recalls it."""
    from lab.runs.recording import read_tensors
    from lab.runs.runner import Run

    config = resolve("pendulum-fuzzy-q-iteration").experiment_config({"gamma": 0.9, "approximator.grid": [21, 11]})
    run_lesson("pendulum-fuzzy-q-iteration", config, tmp_path / "cli", show_progress=False)
    assert "/snapshots/theta" not in read_recording(tmp_path / "cli" / "run.rrd")
    run = Run("pendulum-fuzzy-q-iteration", config, tmp_path / "page", recall=True)
    while run.step() is not None:
        pass
    run.finish()
    recorded = read_tensors(run.recording, "/snapshots/theta")
    assert sorted(recorded) == [it.k for it in run.snapshots] and len(recorded) > 5
    assert all(np.array_equal(recorded[it.k], it.theta) for it in run.snapshots)


def test_the_cleaning_robot_is_drawn_from_its_own_drawing_moving_along_its_rollout(tmp_path):
    """The plant's `drawing` (lab/systems/cleaning_robot.py), not a switch in the recorder: six cells, the robot
    translated to each state of the final rollout, its path above them, the viewer's eye over the row."""
    run_lesson("cleaning-robot-q-iteration", resolve("cleaning-robot-q-iteration").experiment_config(), tmp_path,
               show_progress=False)
    data = read_recording(tmp_path / "run.rrd")
    half_sizes = data["/rollout/plant/cells"][0].column("Boxes3D:half_sizes").to_pylist()[0]
    assert len(half_sizes) == 6
    _, x = scalar_column(data["/rollout/signals/x"], timeline="sim_time")
    moves = np.array([row[0] for batch in data["/rollout/plant/robot"]
                      for row in batch.column("Transform3D:translation").to_pylist()])
    np.testing.assert_array_equal(moves[:, 0], x)  # the robot at each cell the rollout visits
    assert x[-1] in (0.0, 5.0)  # it ends in a cell with a reward
    path = np.asarray(data["/rollout/plant/path"][0].column("LineStrips3D:strips").to_pylist()[0][0])
    np.testing.assert_array_equal(path[:, 0], x)
    np.testing.assert_array_equal(path[:, 2], 0.5)
    eyes = [v["EyeControls3D:position"] for v in views_of(read_blueprint(tmp_path / "run.rrd")).values()
            if "EyeControls3D:position" in v]
    assert eyes == [pytest.approx([2.5, -5.5, 3.5])]
