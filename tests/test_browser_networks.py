"""The neural Q-learners' pages in a real browser: DQN's learning curve and greedy map, and the wheeled
pendulum's study (a controller and a condition run in MuJoCo, the cost table filled in, the trajectories
overlaid, pixels of each controller's colour in the charts)."""

import re
from pathlib import Path

import pytest
from browser import choose, readout, wait_until
from test_page_pictures import missing_series

from lab.ui.views.learning_curve import TRIAL_COLOR
from lab.ui.views.wheeled import COLORS

pytestmark = [pytest.mark.browser, pytest.mark.slow]
ARTIFACTS = Path(__file__).resolve().parent.parent / "test-artifacts"


def test_dqn_page_shows_the_learning_curve_the_greedy_map_and_the_steps(own_tab):
    page, session = own_tab
    choose(page, "lesson", "cartpole-dqn")
    wait_until(lambda: getattr(session.run, "lesson_id", None) == "cartpole-dqn" and session.run.last is not None
               and session.run.last.k >= 20, timeout=120, what="20 DQN episodes")
    wait_until(lambda: int(readout(page, "samples").replace(",", "")) > 200, what="the steps taken")
    assert "/policy/map" in session.view.nodes and "/surface" in session.view.nodes
    wait_until(lambda: not missing_series(page, "learning-curve", {"steps": "#9bb7e8", "mean of 20": "#1f4fb0",
                                                               "greedy": TRIAL_COLOR}),
               what="the learning curve drawn")
    ARTIFACTS.mkdir(exist_ok=True)
    page.screenshot(path=str(ARTIFACTS / "page-cartpole-dqn.png"))


def cell(page, controller: str, condition: int) -> str:
    return page.locator(f"#cost-{controller.lower()}-{condition}").inner_text(timeout=30_000)


def test_wheeled_study_fills_the_cost_table_and_overlays_the_controllers(own_tab):
    page, session = own_tab
    choose(page, "lesson", "wheeled-pendulum-lqr-optsf-nfq")
    wait_until(lambda: getattr(session.run, "lesson_id", None) == "wheeled-pendulum-lqr-optsf-nfq", what="the lesson")
    status = page.locator("#optsf-status")
    wait_until(lambda: status.count() and "optSF ready" in status.inner_text(), timeout=300,
               what="optSF's 100 trajectories on the workers and its fit")
    assert "100 optimal trajectories (0 failed)" in status.inner_text()
    choose(page, "controller", "LQR")
    page.get_by_role("button", name=re.compile(r"^6: x₀ = 0.5 m")).click()
    wait_until(lambda: re.fullmatch(r"\d+\.\d\d", cell(page, "LQR", 6)), timeout=120, what="LQR's cost from 6")
    assert float(cell(page, "LQR", 6)) == pytest.approx(30.91, abs=0.01)  # continuous feedback, as Table 1
    choose(page, "controller", "optSF")
    page.get_by_role("button", name=re.compile(r"^6: x₀ = 0.5 m")).click()
    wait_until(lambda: re.fullmatch(r"\d+\.\d\d", cell(page, "optSF", 6)), timeout=120, what="optSF's cost from 6")
    assert float(cell(page, "optSF", 6)) < 20
    wait_until(lambda: not missing_series(page, "wheeled-tau-chart", {"LQR": COLORS["LQR"], "optSF": COLORS["optSF"]}),
               what="both controllers' torques in the chart")
    assert session.view.playing is not None  # MuJoCo replays the closed loop
    choose(page, "controller", "LQR")
    page.get_by_role("button", name=re.compile(r"^7: x₀ = 0 m")).click()
    wait_until(lambda: cell(page, "LQR", 7) == "not stabilized", timeout=120, what="LQR's verdict on 7")
    assert cell(page, "NFQ", 1) == "–"  # not run yet
    ARTIFACTS.mkdir(exist_ok=True)
    page.locator("#cost-table").evaluate("e => e.scrollIntoView({block: 'center'})")
    page.screenshot(path=str(ARTIFACTS / "page-wheeled-study.png"))


def test_wheeled_page_draws_nfqs_learning_curve_over_seeds(own_tab):
    """The lab's Fig. 6 on the page: two learners of ten episodes here (the lesson's five of 200 take minutes), the
    mean in blue, each seed's curve, the failures marked red above."""
    from lab.ui.classroom import Preset
    from lab.ui.views.wheeled import FAILED_COLOR, MEAN_COLOR

    page, session = own_tab
    lesson = "wheeled-pendulum-lqr-optsf-nfq"
    session.post(lambda: session.apply_preset(Preset(lesson, {"comparison.curve_seeds": 2, "algorithm.max_iter": 10})))
    wait_until(lambda: page.locator("svg#nfq-curves-chart").count() > 0, timeout=300,
               what="NFQ's curves over two seeds, computed on the workers")
    wait_until(lambda: not missing_series(page, "nfq-curves-chart", {"mean": MEAN_COLOR, "failed": FAILED_COLOR}),
               what="the mean curve and the failure marks")
    text = page.locator("#nfq-curves").inner_text()
    assert "mean of 2 seeds" in text and "failed episodes in all" in text
    page.locator("#nfq-curves").evaluate("e => e.scrollIntoView({block: 'center'})")
    page.screenshot(path=str(ARTIFACTS / "page-wheeled-nfq-curves.png"))
