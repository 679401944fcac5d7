"""DQN on the cart-pole as the lesson runs it: from five seeds, at least four networks balance the pole for the
whole 500 steps from every one of the lesson's starts, and from 100 other starts of the same distribution. The
five runs are jobs on the lab's own executor (two worker processes)."""

import pytest

from lab.compute.executor import LocalExecutor, map_jobs
from lab.lessons import resolve
from lab.runs.runner import run_lesson

pytestmark = pytest.mark.slow
LESSON = "cartpole-dqn"


def balance_of(seed: int, out: str) -> dict:
    config = resolve(LESSON).experiment_config({"seed": seed})
    summary = run_lesson(LESSON, config, out, show_progress=False).summary
    return {**summary["balance"], "stopped_by": summary["stopped_by"], "iterations": summary["iterations"]}


def test_dqn_balances_the_cart_pole_from_the_lessons_starts_for_four_of_five_seeds(tmp_path):
    executor = LocalExecutor(2)
    try:
        results = map_jobs(executor, balance_of, [(s, str(tmp_path / f"seed-{s}")) for s in range(5)], timeout=600)
    finally:
        executor.close()
    solved = [r for r in results if r["balanced"] == r["starts"] == 10 and r["of"] == 500]
    assert len(solved) >= 4, results
    assert all(r["held_out_balanced"] >= 90 for r in solved), results
    for r in results:  # a run that ends early ends because it is solved, and says so (not "max_iter")
        early = r["iterations"] < resolve(LESSON).experiment_config({}).algorithm.max_iter
        assert (r["stopped_by"]["state"] == "solved") == early, r
        assert not early or "balanced all 10 of the lesson's starts" in r["stopped_by"]["why"], r
