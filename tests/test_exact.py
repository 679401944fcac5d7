"""The exact reference Q* (fine-grid fuzzy Q-iteration) and the theory's bounds measured against it."""

import json

import numpy as np
import pytest
from test_recording import scalar_column

from lab.experiments import QExperiment, cache, exact
from lab.lessons import resolve
from lab.runs.recording import read_recording
from lab.runs.runner import run_lesson

LESSON = "pendulum-fuzzy-q-iteration"


def fuzzy(grid=(41, 21), **overrides) -> QExperiment:
    return QExperiment(resolve(LESSON).experiment_config({"approximator.grid": list(grid), "algorithm.tol": 1e-8,
                                                          "algorithm.max_iter": 20_000, **overrides}))


def fixed_point(exp: QExperiment) -> np.ndarray:
    for it in exp.iterates():
        if exp.done(it):
            return it.theta
    raise AssertionError("did not converge")


def test_the_reference_converges_and_is_kept_on_disk(monkeypatch):
    ref = exact.reference(fuzzy())
    assert ref.delta <= exact.REFERENCE_TOL and ref.grid.shape == exact.REFERENCE_SHAPE
    assert ref.theta.shape == (401 * 201, 5)
    files = list((cache.cache_dir() / "reference").glob("*.npz"))
    assert files
    exact._MEMORY.clear()  # a fresh process: the reference comes from the disk, never computed again
    monkeypatch.setattr(exact, "solve", lambda *a, **k: pytest.fail("computed again"))
    again = exact.reference(fuzzy(grid=(11, 7)))  # another grid of the lesson: the same problem, the same Q*
    assert np.array_equal(again.theta, ref.theta) and again.settings == ref.settings
    other = exact.settings_of(fuzzy(gamma=0.95))
    assert cache.key_of(other) != cache.key_of(ref.settings)  # γ is part of the problem


def test_refining_the_reference_further_moves_v_star_less_each_time(monkeypatch):
    """V* on the lesson's 41 × 21 centers from 101 × 51, 201 × 101 and 401 × 201 references: each doubling changes it
    less (the references converge), and the last doubling by at most 90 (measured 86; V* spans 0 to −5287): the
    reference's own error is of that order, an eighth of the 41 × 21 solution's 660."""
    centers = fuzzy().basis.centers
    v = {}
    for shape in ((101, 51), (201, 101), (401, 201)):
        monkeypatch.setattr(exact, "REFERENCE_SHAPE", shape)
        v[shape] = exact.reference(fuzzy()).q(centers).max(axis=1)
    coarse = np.abs(v[(201, 101)] - v[(101, 51)]).max()
    fine = np.abs(v[(401, 201)] - v[(201, 101)]).max()
    assert fine < 0.75 * coarse and fine <= 90, (coarse, fine)


@pytest.mark.slow
def test_the_fuzzy_bound_holds_and_the_error_falls_as_the_grid_refines():
    """‖Q* − Fθ*‖∞ ≤ 2ε/(1 − γ) on the default grid and two coarser ones; the measured error falls with the number
    of basis functions N with the order `exact.order` reports (a log-log fit), between N^-0.7 and N^-0.2."""
    ref = exact.reference(fuzzy())
    sizes, errors = [], []
    for grid in ((11, 7), (21, 11), (41, 21)):
        exp = fuzzy(grid)
        c = exact.Comparison(exp, ref)
        error = c.errors(fixed_point(exp))["error_q"]
        assert error <= c.bounds.q_error, (grid, error, c.bounds.q_error)
        assert c.bounds.q_error > c.epsilon > 0
        sizes.append(exp.basis.n_features)
        errors.append(error)
    assert errors[0] > errors[1] > errors[2]
    order = exact.order(sizes, errors)
    assert -0.7 < order < -0.2
    assert order == pytest.approx(np.polyfit(np.log(sizes), np.log(errors), 1)[0])


def test_the_bound_is_called_vacuous_when_it_exceeds_every_gap_between_returns():
    b = exact.Bounds(epsilon=1.0, gamma=0.9, return_span=100.0)
    assert b.q_error == pytest.approx(20.0) and b.suboptimality == pytest.approx(400.0)
    assert not b.vacuous(b.q_error) and b.vacuous(b.suboptimality)
    assert exact.api_bound(1.0, 0.9) == pytest.approx(180.0)


def test_policy_evaluation_of_the_exact_greedy_policy_gives_back_q_star():
    """Q^h for h = argmax Q*: Q* itself (to the iteration's tolerance, amplified by 1/(1 − γ))."""
    exp = fuzzy()
    ref = exact.reference(exp)
    q_h = exact.evaluate_policy(ref, exp.problem, ref.theta.argmax(axis=1))
    assert np.abs(q_h - ref.theta).max() < 1e-6 / (1 - ref.gamma) * 10


def test_a_run_with_the_reference_records_its_errors_and_the_bounds(tmp_path):
    config = resolve(LESSON).experiment_config({"evaluation.reference": True})
    result = run_lesson(LESSON, config, tmp_path, show_progress=False)
    summary = json.loads((tmp_path / "summary.json").read_text())
    ref = summary["reference"]
    snapshots = [h for h in summary["history"] if "error_v" in h]
    assert snapshots and snapshots[-1]["k"] == summary["iterations"]
    assert ref["error_v"] == snapshots[-1]["error_v"] <= ref["error_q"] <= ref["bound_q"]
    assert ref["bound_q_vacuous"] == (ref["bound_q"] >= ref["return_span"]) and ref["epsilon"] > 0
    assert 0 < ref["suboptimality"] <= ref["bound_suboptimality"] and ref["success_exact"]
    assert ref["return"] == result.summary["evaluation"]["return"] <= ref["return_exact"] + 1.0
    # what the lesson's narrative says of the default grid: error ≈ 660, bound ≈ 26 700 (vacuous, span ≈ 14 000),
    # 13 % of the states with another greedy action, a return within 2 of the exact policy's, the error curve
    # falling first and then rising a little to its final value
    assert 600 < ref["error_v"] < 720 and 25_000 < ref["bound_q"] < 28_000 and 13_000 < ref["return_span"] < 15_000
    assert 0.10 < ref["policy_differs"] < 0.16 and abs(ref["return"] - ref["return_exact"]) < 2
    errors = [h["error_v"] for h in snapshots]
    assert min(errors) < 0.9 * errors[-1] and errors.index(min(errors)) < len(errors) - 3
    ks, values = scalar_column(read_recording(tmp_path / "run.rrd")["/reference/error_v"])
    assert ks.tolist() == [h["k"] for h in snapshots]
    assert values.tolist() == [h["error_v"] for h in snapshots]
    assert "/reference/error" in read_recording(tmp_path / "run.rrd")


def test_lspi_reports_the_api_bound_and_q_learning_none(tmp_path):
    """LSPI: sub-optimality ≤ 2γε/(1 − γ)² with ε its final policy's evaluation error; Q-learning: no bound."""
    for lesson, bound in (("pendulum-lspi", True), ("pendulum-q-learning", False)):
        config = resolve(lesson).experiment_config({"evaluation.reference": True})
        run_lesson(lesson, config, tmp_path / lesson, show_progress=False)
        ref = json.loads((tmp_path / lesson / "summary.json").read_text())["reference"]
        assert ref["bound_q"] is None
        if bound:
            assert ref["suboptimality"] <= ref["bound_suboptimality"] == pytest.approx(
                exact.api_bound(ref["epsilon"], config.gamma))
        else:
            assert ref["bound_suboptimality"] is None and "no ∞-norm bound" in ref["epsilon_is"]


def test_the_reference_is_refused_where_there_is_no_q_star_to_compare(tmp_path):
    from lab.spec.config import ConfigError

    for lesson in ("aircraft-riccati", "pendulum-actor-critic", "cartpole-lqr-balance"):
        with pytest.raises((ConfigError, ValueError), match="evaluation.reference"):
            resolve(lesson).experiment_config({"evaluation.reference": True})


@pytest.mark.slow
def test_avi_vs_api_lesson_the_two_on_the_same_samples_as_its_narrative_says(tmp_path, monkeypatch):
    """LSPI settles after 9 iterations (greedy actions changed 4381 → … → 0) while its distance to V* jumps; fitted
    Q-iteration runs its 400, its distance falls to about 650 near iteration 76 and rises again to about 1030; from
    the start LSPI's policy earns more (−2070 vs −2133), in the sup norm fitted Q-iteration's is closer (330 vs 490).
    At γ = 0.9 LSPI settles in 5 and its bound stays vacuous."""
    seen = []
    original = QExperiment.transitions
    monkeypatch.setattr(QExperiment, "transitions", lambda self, rng: seen.append(original(self, rng)) or seen[-1])
    lesson = resolve("avi-vs-api")
    out = {}
    for name in ("lspi", "fitted_q_iteration"):
        run_lesson(lesson.id, lesson.experiment_config({"algorithm.name": name}), tmp_path / name, show_progress=False)
        out[name] = json.loads((tmp_path / name / "summary.json").read_text())
    assert len(seen) == 2 and np.array_equal(seen[0].x, seen[1].x) and np.array_equal(seen[0].u, seen[1].u)
    lspi, fqi = out["lspi"], out["fitted_q_iteration"]
    changes = [h["policy_changes"] for h in lspi["history"]]
    assert lspi["iterations"] == 9 and changes[0] > 4000 and changes[-1] == 0
    errors = [h["error_v"] for h in lspi["history"] if "error_v" in h]
    assert any(b > 2 * a for a, b in zip(errors, errors[1:]))  # it jumps while the policy changes
    snapshots = [(h["k"], h["error_v"]) for h in fqi["history"] if "error_v" in h]
    k_min, e_min = min(snapshots, key=lambda s: s[1])
    assert fqi["iterations"] == 400 and 50 <= k_min <= 110 and e_min < 0.75 * snapshots[-1][1]
    assert 600 < e_min < 700 and 980 < snapshots[-1][1] < 1080
    a, b = lspi["reference"], fqi["reference"]
    assert b["return"] + 40 < a["return"] < a["return_exact"] and b["suboptimality"] < 0.75 * a["suboptimality"]
    run_lesson(lesson.id, lesson.experiment_config({"gamma": 0.9}), tmp_path / "g09", show_progress=False)
    low = json.loads((tmp_path / "g09" / "summary.json").read_text())
    assert low["iterations"] == 5 and low["reference"]["error_v"] < 100
    assert low["reference"]["bound_suboptimality_vacuous"]


def test_a_damaged_cached_reference_is_computed_again(monkeypatch):
    exp = fuzzy()
    ref = exact.reference(exp)
    path = cache.cache_dir() / "reference" / f"{cache.key_of(ref.settings)}.npz"
    path.write_bytes(b"not a zip file")
    exact._MEMORY.clear()
    again = exact.reference(exp)
    assert np.array_equal(again.theta, ref.theta) and np.load(path)["theta"].shape == ref.theta.shape


def test_the_disk_cache_keeps_only_the_most_recently_used_references(tmp_path):
    import os

    for i in range(5):
        (tmp_path / f"r{i}.npz").write_bytes(b"x")
        (tmp_path / f"r{i}.lock").write_bytes(b"")
        os.utime(tmp_path / f"r{i}.npz", (1000 + i, 1000 + i))
    cache.prune(tmp_path, keep=2)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r3.lock", "r3.npz", "r4.lock", "r4.npz"]
