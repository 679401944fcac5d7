"""Why a run stopped, in summary.json's `stopped_by` and the page's state readout: the tolerance, the iteration
limit, a direct solution, the network's own 'solved' rule, the end of an MPC closed loop."""

import numpy as np

from lab.algorithms.iterate import Iterate
from lab.experiments import make_experiment
from lab.lessons import resolve
from lab.runs.runner import run_lesson


def stopped_by(lesson: str, tmp_path, **overrides) -> dict:
    config = resolve(lesson).experiment_config(overrides)
    return run_lesson(lesson, config, str(tmp_path / "run"), show_progress=False).summary["stopped_by"]


def test_a_run_that_meets_its_tolerance_says_so_with_the_numbers(tmp_path):
    by = stopped_by("pendulum-fuzzy-q-iteration", tmp_path)
    assert by["state"] == "converged" and by["why"].startswith("δ = ") and "≤ algorithm.tol = 1e-05" in by["why"]


def test_a_run_cut_by_its_iteration_limit_says_which_limit(tmp_path):
    by = stopped_by("pendulum-fuzzy-q-iteration", tmp_path, **{"algorithm.max_iter": 7})
    assert by == {"state": "stopped (max_iter)", "why": "the iteration limit: algorithm.max_iter = 7"}


def test_a_direct_solution_is_not_said_to_have_iterated(tmp_path):
    by = stopped_by("pendulum-lqr-balance", tmp_path)
    assert by["state"] == "converged" and by["why"].startswith("solved directly in one step")


def test_dqn_stops_as_solved_only_when_its_greedy_network_balanced_every_start():
    exp = make_experiment(resolve("cartpole-dqn").experiment_config({}))
    n, limit = exp.settings.check_starts, exp.config.algorithm.max_iter
    solved = Iterate(k=70, delta=1.0, theta=np.zeros(1), diagnostics={"greedy_balanced": n})
    assert exp.done(solved) and exp.stop_reason(solved) == (
        "solved", f"at episode 70 the greedy network balanced all {n} of the lesson's starts")
    last = Iterate(k=limit, delta=1.0, theta=np.zeros(1), diagnostics={"greedy_balanced": n - 1})
    assert exp.done(last) and exp.stop_reason(last)[0] == "stopped (max_iter)"
    assert not exp.done(Iterate(k=70, delta=1.0, theta=np.zeros(1), diagnostics={"greedy_balanced": n - 1}))


def test_an_mpc_run_ends_with_its_closed_loop(tmp_path):
    by = stopped_by("double-integrator-mpc-vs-lqr", tmp_path, **{"mpc.steps": 5})
    assert by == {"state": "done", "why": "all 5 steps of the closed loop (mpc.steps)"}
