"""The `lab` command's contracts, as the README's "Running lessons headless" gives them (and the shared DESIGN.md the
other tools rely on, outside this repository): exit codes, summary.json, params.npz."""

import json
import subprocess
import sys

import numpy as np
import pytest

from lab.lessons import all_lessons


def lab(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "lab", *args], capture_output=True, text=True, cwd=cwd, timeout=300)


@pytest.mark.parametrize(
    "args, names",
    [
        (["--set", "gamma=1.5"], "gamma"),
        (["--set", "gamma=-0.1"], "gamma"),
        (["--set", "approximator.grid=[1,11]"], "approximator.grid"),
        (["--set", "approximator.grid=[21]"], "approximator.grid"),
        (["--set", "actions=[]"], "actions"),
        (["--set", "algorithm.tol=-1"], "algorithm.tol"),
        (["--set", "gama=0.9"], "gama"),
        (["--set", "gamma"], "key=value"),
        (["--set", "reward.type=sparse"], "reward.type"),
        (["--set", "actions=[-5,5]"], "actions"),
        (["--set", "samples=abc"], "samples"),
        (["--seed", "-3"], "seed"),
    ],
)
def test_bad_input_exits_2_with_one_line_naming_the_field(tmp_path, args, names):
    r = lab("run", "pendulum-fuzzy-q-iteration", "--out", str(tmp_path / "out"), *args)
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and names in lines[0] and "Traceback" not in r.stderr, r.stderr
    assert not (tmp_path / "out").exists()


def test_unknown_lesson_lists_the_known_ones(tmp_path):
    r = lab("run", "no-such-lesson")
    assert r.returncode == 2 and "pendulum-fuzzy-q-iteration" in r.stderr and len(r.stderr.splitlines()) == 1


def test_invalid_lesson_file_names_the_file_and_field(tmp_path):
    bad = tmp_path / "09-broken.toml"
    bad.write_text('title = "x"\n[config]\nsystem = "pendulum"\ngamma = 2\n[config.algorithm]\nname = "lspi"\n')
    r = lab("run", str(bad))
    assert r.returncode == 2 and "09-broken.toml" in r.stderr and "gamma" in r.stderr


def test_lessons_lists_every_lesson():
    r = lab("lessons")
    assert r.returncode == 0
    for lesson in all_lessons():
        assert lesson.id in r.stdout and lesson.title in r.stdout


def test_run_writes_the_contract_files(tmp_path):
    r = lab("run", "pendulum-lspi", "--out", str(tmp_path), "--seed", "4", "--quiet")
    assert r.returncode == 0, r.stderr
    s = json.loads((tmp_path / "summary.json").read_text())
    for key in ("lesson", "algorithm", "config", "seed", "iterations", "converged", "history", "evaluation",
                "wall_time_s", "versions"):
        assert key in s
    assert s["lesson"] == "pendulum-lspi" and s["seed"] == 4 and s["config"]["seed"] == 4
    t = s["timing"]  # where the run's time went: disjoint parts of wall_time_s
    assert set(t) == {"starting_s", "algorithm_s", "evaluation_s", "recording_s", "writing_s"}
    assert min(t.values()) > 0 and sum(t.values()) <= s["wall_time_s"]
    assert s["config"]["approximator"]["grid"] == [15, 9]  # fully resolved
    assert all({"k", "delta"} <= set(h) for h in s["history"]) and len(s["history"]) == s["iterations"]
    assert set(s["evaluation"]) >= {"return", "success", "time_to_goal_s", "initial_state"}
    p = np.load(tmp_path / "params.npz")
    assert p["theta"].shape == (135, 2) and p["centers"].shape == (135, 2)
    np.testing.assert_array_equal(p["actions"].ravel(), [-3, 3])
    assert (tmp_path / "run.rrd").stat().st_size > 0


def test_same_seed_gives_identical_summaries(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    for out in (a, b):
        assert lab("run", "pendulum-fitted-q-iteration", "--out", str(out), "--seed", "3", "--quiet",
                   "--set", "algorithm.max_iter=30").returncode == 0
    sa, sb = (json.loads((d / "summary.json").read_text()) for d in (a, b))
    for s in (sa, sb):
        s.pop("wall_time_s")
        s.pop("timing")
        s.pop("recording")
    assert sa == sb
    np.testing.assert_array_equal(np.load(a / "params.npz")["theta"], np.load(b / "params.npz")["theta"])
    other = tmp_path / "c"
    assert lab("run", "pendulum-fitted-q-iteration", "--out", str(other), "--seed", "4", "--quiet",
               "--set", "algorithm.max_iter=30").returncode == 0
    assert json.loads((other / "summary.json").read_text())["history"] != sa["history"]


def test_set_values_reach_the_run(tmp_path):
    r = lab("run", "pendulum-fuzzy-q-iteration", "--out", str(tmp_path), "--quiet",
            "--set", "gamma=0.9", "--set", "approximator.grid=[21,11]", "--set", "actions=[-3,0,3]")
    assert r.returncode == 0, r.stderr
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["config"]["gamma"] == 0.9 and s["config"]["actions"] == [-3, 0, 3]
    assert np.load(tmp_path / "params.npz")["theta"].shape == (231, 3)


def test_default_output_folder_is_under_runs(tmp_path):
    r = lab("run", "cleaning-robot-q-iteration", "--quiet", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    (folder,) = (tmp_path / "runs").iterdir()
    assert folder.name.endswith("-cleaning-robot-q-iteration") and (folder / "summary.json").exists()


def test_lqr_run_writes_P_and_K_and_the_dare_solution(tmp_path):
    r = lab("run", "aircraft-riccati", "--out", str(tmp_path), "--quiet")
    assert r.returncode == 0, r.stderr
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["algorithm"] == "riccati_vi_vs_pi" and s["converged"] and s["config"]["gamma"] == 1.0
    assert all({"k", "delta", "error", "error_pi"} <= set(h) for h in s["history"])
    assert s["history"][-1]["error"] < 1e-7 and s["lqr"]["stabilizing"]
    assert s["evaluation"]["success"] and s["evaluation"]["return"] < 0  # RL sign: the return is minus the cost
    p = np.load(tmp_path / "params.npz")
    assert p["P"].shape == (5, 5) and p["K"].shape == (2, 5)
    np.testing.assert_allclose(p["K"], p["K_star"], rtol=1e-7)
    np.testing.assert_allclose(p["K"], s["lqr"]["K_star"], rtol=1e-7)
    # the evaluation's return is −x₀ᵀP*x₀ up to the truncation of the 150-step rollout
    x0 = np.array(s["evaluation"]["initial_state"])
    assert s["evaluation"]["return"] == pytest.approx(-x0 @ p["P_star"] @ x0, rel=1e-3)


@pytest.mark.parametrize(
    "args, message",
    [
        (["aircraft-q-learning", "--set", "lqr.noise=0"], "persistently exciting"),
        (["aircraft-riccati", "--set", "algorithm.name=riccati_pi", "--set", "lqr.initial_gain=[0,0,0,0,0,0,0,0,0,0]"],
         "stabilizing K0"),
    ],
)
def test_algorithm_refusals_exit_1_with_a_reason_and_keep_the_partial_run(tmp_path, args, message):
    r = lab("run", *args, "--out", str(tmp_path), "--quiet")
    assert r.returncode == 1 and message in r.stderr and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
    assert json.loads((tmp_path / "summary.json").read_text())["interrupted"]


@pytest.mark.parametrize(
    "args, names",
    [
        (["aircraft-riccati", "--set", "lqr.initial_gain=[1,2]"], "lqr.initial_gain"),
        (["aircraft-riccati", "--set", "lqr.k=1"], "lqr.k"),
        (["aircraft-riccati", "--set", "algorithm.name=lspi", "--set", "gamma=0.9"], "algorithm.name"),
        (["pendulum-lqr-balance", "--set", "algorithm.name=hdp"], "linear plant"),
        (["pendulum-fuzzy-q-iteration", "--set", "gamma=1"], "gamma"),
        (["scalar-lqr-discount", "--set", "reward.r=0"], "reward.r"),
    ],
)
def test_lqr_bad_input_exits_2_naming_the_field(tmp_path, args, names):
    r = lab("run", *args, "--out", str(tmp_path))
    assert r.returncode == 2 and names in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
