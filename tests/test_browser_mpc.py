"""The MPC lesson's page in a real browser: one step per QP (pause, step), the phase plane with the realized and
the predicted trajectories and the clipped LQR's, the input against its bound, both policy maps in the scene."""

from pathlib import Path

import numpy as np
import pytest
from browser import choose, wait_until
from test_page_pictures import missing_series

from lab.ui.views.mpc import LQR_COLOR, MPC_COLOR

pytestmark = [pytest.mark.browser, pytest.mark.slow]
ARTIFACTS = Path(__file__).resolve().parent.parent / "test-artifacts"
LESSON = "double-integrator-mpc-vs-lqr"


def test_mpc_page_steps_one_qp_at_a_time_and_draws_plan_realized_path_and_maps(own_tab):
    page, session = own_tab
    choose(page, "lesson", LESSON)
    wait_until(lambda: getattr(session.run, "lesson_id", None) == LESSON and session.run.last is not None
               and session.run.last.k >= 3, timeout=120, what="three MPC steps")
    page.get_by_role("button", name="Pause").click()
    wait_until(lambda: not session.playing, what="pause")
    k = session.run.last.k
    page.get_by_role("button", name="Step").click()
    wait_until(lambda: session.run.last.k == k + 1, what="one more MPC step")
    wait_until(lambda: f"step {k + 1}: QP solved" in page.locator("#mpc-readout").inner_text(), what="its readout")
    wait_until(lambda: not missing_series(page, "mpc-phase-chart", {"MPC": MPC_COLOR, "LQR": LQR_COLOR}),
               what="the phase plane drawn")
    wait_until(lambda: not missing_series(page, "mpc-input-chart", {"MPC": MPC_COLOR}), what="the inputs drawn")
    wait_until(lambda: "/mpc/map" in session.view.nodes and "/lqr/map" in session.view.nodes, timeout=60,
               what="both policy maps (a QP per map point, in the worker)")
    assert "grey: MPC's QP infeasible" in page.locator("#mpc-map-note").inner_text()
    assert page.locator("#mpc-table").inner_text().count("0") >= 2  # no violation, no infeasible step
    ARTIFACTS.mkdir(exist_ok=True)
    page.screenshot(path=str(ARTIFACTS / "page-mpc.png"))
    page.get_by_role("button", name="Play").click()  # the tab as the next test expects it
    wait_until(lambda: session.playing, what="play")


RL_LESSON = "oscillating-masses-rl-mpc"


def test_rl_mpc_page_draws_the_fits_the_nominal_lines_the_value_surface_and_the_masses(own_tab):
    from lab.ui.views.rl_mpc import LEARNED_COLOR, NOMINAL_COLORS

    page, session = own_tab
    choose(page, "lesson", RL_LESSON)
    wait_until(lambda: getattr(session.run, "lesson_id", None) == RL_LESSON and session.run.stopped
               and session.run.extras.get("rl_mpc_baselines") is not None, timeout=120,
               what="the ten fits and the nominal MPCs' scores")
    colors = {"RL + MPC": LEARNED_COLOR, **{f"nominal {i}": c for i, c in enumerate(NOMINAL_COLORS)}}
    wait_until(lambda: not missing_series(page, "rl-mpc-curve", colors), what="the fits and the nominal lines")
    wait_until(lambda: not missing_series(page, "rl-mpc-loops", colors), what="every controller's ‖x‖∞")
    table = page.locator("#rl-mpc-table").inner_text()
    returns = {line.split("\t")[0]: float(line.split("\t")[1]) for line in table.splitlines() if "MPC" in line}
    assert returns["RL + MPC N = 1"] > returns["MPC N = 1, its model"]  # the learned value pays
    assert returns["MPC N = 10, true model"] > returns["MPC N = 10, its model"]  # the wrong model costs
    assert {"/surface", "/policy/map"} <= set(session.view.nodes)
    wait_until(lambda: page.locator("#rl-mpc-combined-chart").count() > 0, timeout=120,
               what="the combined picture (six models), once the fits end")
    combined = {"RL + MPC": LEARNED_COLOR, "N = 10": NOMINAL_COLORS[0], "N = 1": NOMINAL_COLORS[1],
                "good model": NOMINAL_COLORS[2]}
    wait_until(lambda: not missing_series(page, "rl-mpc-combined-chart", combined), what="the combined picture's lines")
    text = page.locator("#rl-mpc-combined").inner_text()
    assert "model error" in text and "baseline: N = 10, bad model" in text
    ARTIFACTS.mkdir(exist_ok=True)
    page.locator("#rl-mpc-combined-chart").scroll_into_view_if_needed()
    page.screenshot(path=str(ARTIFACTS / "page-rl-mpc.png"))
    page.get_by_text("animate plant").click()  # the test server starts with animation off
    wait_until(lambda: session.view.replay is not None and session.view.replay_at > 0,
               what="MuJoCo replaying RL + MPC's closed loop")
    page.get_by_text("animate plant").click()


PID_LESSON = "pid-tuning"


def test_pid_page_overlays_the_responses_the_linear_prediction_and_the_inputs(own_tab):
    from lab.ui.views.pid import COLORS, LINEAR_COLOR

    page, session = own_tab
    choose(page, "lesson", PID_LESSON)
    wait_until(lambda: getattr(session.run, "lesson_id", None) == PID_LESSON and session.run.stopped
               and session.run.extras.get("pid_analysis") is not None and len(session.view.responses) == 4,
               timeout=120, what="the four step responses and python-control's analysis")
    names = {"P": COLORS[0], "PI": COLORS[1], "PID": COLORS[2]}
    wait_until(lambda: not missing_series(page, "pid-output-chart", {**names, "linear": LINEAR_COLOR}),
               what="the responses and the linear one")
    wait_until(lambda: not missing_series(page, "pid-input-chart", names), what="the inputs")
    table = page.locator("#pid-table").inner_text()
    assert "not settled" in table and "PID, no anti-windup" in table
    assert "G(s) = φ(s)/u(s) = 29.54 / (s² + 1.599 s + 118.6)" in page.locator("#pid-formula").inner_text()
    ARTIFACTS.mkdir(exist_ok=True)
    page.screenshot(path=str(ARTIFACTS / "page-pid.png"))
    page.get_by_text("animate plant").click()
    wait_until(lambda: session.view.replay_at > 0, what="MuJoCo replaying PID's response")
    page.get_by_text("animate plant").click()


NMPC_LESSON = "pendulum-nmpc-swing-up"


def test_nmpc_page_draws_the_swing_up_its_plan_and_the_solver(own_tab):
    from lab.ui.views.nmpc import PLAN_COLOR, REALIZED_COLOR

    page, session = own_tab
    choose(page, "lesson", NMPC_LESSON)
    wait_until(lambda: getattr(session.run, "lesson_id", None) == NMPC_LESSON, what="the lesson's run")
    if session.playing:  # paused at once, the swing-up (13 periods at 5 a second) is still under way on any machine
        page.get_by_role("button", name="Pause").click()
        wait_until(lambda: not session.playing, what="pause")
    wait_until(lambda: session.run.last is not None, timeout=120, what="the first NMPC period")
    k = session.run.last.k
    page.get_by_role("button", name="Step").click()
    wait_until(lambda: session.run.last.k == k + 1, what="one more NMPC period")
    wait_until(lambda: f"period {k + 1}: u = " in page.locator("#nmpc-readout").inner_text(), what="its readout")
    assert "IPOPT solved" in page.locator("#nmpc-readout").inner_text()
    plan = session.run.last.trajectory
    assert np.ptp(plan[:, 0]) > 0.5  # mid-swing: the plan is a curve, not a point
    wait_until(lambda: not missing_series(page, "nmpc-phase-chart", {"realized": REALIZED_COLOR, "plan": PLAN_COLOR}),
               what="the phase plane")
    wait_until(lambda: not missing_series(page, "nmpc-input-chart", {"u": REALIZED_COLOR}), what="the input")
    ARTIFACTS.mkdir(exist_ok=True)
    page.screenshot(path=str(ARTIFACTS / "page-nmpc.png"))
    page.get_by_role("button", name="Play").click()
    wait_until(lambda: "up at t = 0.65 s" in page.locator("#nmpc-readout").inner_text(), timeout=60,
               what="the pendulum up (the headless run's time)")
