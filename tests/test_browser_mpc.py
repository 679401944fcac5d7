"""The MPC lesson's page in a real browser: one step per QP (pause, step), the phase plane with the realized and
the predicted trajectories and the clipped LQR's, the input against its bound, both policy maps in the scene."""

from pathlib import Path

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
