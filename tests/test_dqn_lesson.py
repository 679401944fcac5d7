"""DQN on the cart-pole as the lesson runs it: from five seeds, at least four networks balance the pole for the
whole 500 steps from every one of the lesson's starts, and from 100 other starts of the same distribution. The
five runs are jobs on the lab's own executor (two worker processes)."""

import pytest

from lab.executor import LocalExecutor, map_jobs
from lab.lessons import resolve
from lab.runner import run_lesson

pytestmark = pytest.mark.slow
LESSON = "cartpole-dqn"


def balance_of(seed: int, out: str) -> dict:
    config = resolve(LESSON).experiment_config({"seed": seed})
    return run_lesson(LESSON, config, out, show_progress=False).summary["balance"]


def test_dqn_balances_the_cart_pole_from_the_lessons_starts_for_four_of_five_seeds(tmp_path):
    executor = LocalExecutor(2)
    try:
        results = map_jobs(executor, balance_of, [(s, str(tmp_path / f"seed-{s}")) for s in range(5)], timeout=600)
    finally:
        executor.close()
    solved = [r for r in results if r["balanced"] == r["starts"] == 10 and r["of"] == 500]
    assert len(solved) >= 4, results
    assert all(r["held_out_balanced"] >= 90 for r in solved), results
