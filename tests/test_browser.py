"""The real page in a real browser: load, change γ, watch it re-converge; sessions; bad input; teardown."""

import threading
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pytest
from browser import (
    choose,
    free_port,
    number_box,
    readout,
    text_box,
    type_into,
    wait_until,
)

from lab.compute.executor import LocalExecutor
from lab.runs.recording import read_recording
from lab.ui.app import LabApp

pytestmark = [pytest.mark.browser, pytest.mark.slow]
ARTIFACTS = Path(__file__).resolve().parent.parent / "test-artifacts"


@pytest.fixture(scope="module")
def app(tmp_path_factory):
    runs = tmp_path_factory.mktemp("runs")
    # the workers import tests/faults.py: one configuration (γ = 0.901) fails mid-run, as a bug in an algorithm would
    lab = LabApp(port=free_port(), runs_dir=runs, animate=False, executor=LocalExecutor(2, imports=("faults",)))
    yield lab
    lab.stop()


class Tab(NamedTuple):
    context: object
    page: object
    session: object


@pytest.fixture
def open_tab(app, browser):
    """Open a browser tab on the lab, wait for its first run, return it with its server-side session.

    Every tab a test opens is closed afterwards, also when the test fails."""
    contexts = []

    def open_one() -> Tab:
        before = set(app.sessions)
        context = browser.new_context(viewport={"width": 1400, "height": 900})
        contexts.append(context)
        page = context.new_page()
        page.goto(app.url)
        wait_until(lambda: readout(page, "state") == "converged", what="the default run to converge")
        session = wait_until(lambda: next((s for cid, s in app.sessions.items() if cid not in before), None),
                             what="the tab's session")
        return Tab(context, page, session)

    yield open_one
    for context in contexts:
        context.close()


def rrd_gamma(path: Path) -> float:
    return read_recording(path)["/__properties/config"][0].to_pydict()["gamma"][0][0]


def test_change_gamma_reruns_converges_and_records(app, open_tab):
    _, page, session = open_tab()
    first = session.run
    assert readout(page, "gamma") == "0.98" and int(readout(page, "k")) == first.last.k

    type_into(number_box(page, "γ (discount)"), "0.9")
    new = wait_until(lambda: session.run if session.run is not first else None, what="the new run to start")
    frames_at_start = session.frames  # counted from the server's start of the run: the browser's latency aside
    wait_until(lambda: new.stopped, what="the new run to stop")
    frames = session.frames - frames_at_start
    wait_until(lambda: readout(page, "gamma") == "0.9", what="the page to show the new run")
    wait_until(lambda: readout(page, "state") == "converged", what="the new run to converge")
    k_new = int(readout(page, "k"))
    # paced at 500 iterations/s, i.e. ~25 per 20 Hz frame: far more than one iterate per frame
    assert k_new > 2 * frames
    assert 100 < k_new < first.last.k  # γ = 0.9 converges in fewer sweeps (~150 vs 668)

    new = session.run
    assert new is not first
    wait_until(lambda: first.summary is not None, what="the superseded run finished into its folder by its worker")
    assert first.summary["interrupted"] or first.summary["converged"]
    assert rrd_gamma(first.recording) == 0.98
    wait_until(lambda: new.summary is not None, what="the new run's summary")
    assert rrd_gamma(new.recording) == 0.9
    ARTIFACTS.mkdir(exist_ok=True)
    shot = ARTIFACTS / "page-pendulum-fuzzy-q-iteration.png"
    page.screenshot(path=str(shot))
    canvas = page.locator("canvas").first.screenshot()
    assert distinct_colors(canvas) > 200, "the 3D canvas looks blank"


def distinct_colors(png: bytes) -> int:
    import io

    import imageio.v3 as iio  # viser's own image dependency

    pixels = iio.imread(io.BytesIO(png))[..., :3].reshape(-1, 3)
    return len(np.unique(pixels, axis=0))


def test_two_tabs_are_independent_sessions(app, open_tab):
    _, page_a, a = open_tab()
    _, page_b, b = open_tab()
    run_b, k_b = b.run, readout(page_b, "k")

    type_into(number_box(page_a, "γ (discount)"), "0.95")
    wait_until(lambda: readout(page_a, "gamma") == "0.95", what="tab A's new run")
    wait_until(lambda: readout(page_a, "state") == "converged", what="tab A to converge")
    assert b.run is run_b and b.config.gamma == 0.98 and b.runs_started == 1
    assert readout(page_b, "gamma") == "0.98" and readout(page_b, "k") == k_b
    assert a.run.recording != b.run.recording


def test_bad_input_shows_a_message_and_the_run_goes_on(app, open_tab):
    _, page, session = open_tab()
    type_into(number_box(page, "grid alpha"), "301")  # 301 × 21: a valid grid, a new run
    wait_until(lambda: session.run.config.approximator.grid == [301, 21], what="the 301 × 21 run")
    run = session.run
    recording = str(run.recording)
    wait_until(lambda: readout(page, "recording") == recording and readout(page, "state") == "converged",
               what="the page to show the 301 × 21 run converged")
    type_into(number_box(page, "grid alpha_dot"), "301")  # 301 × 301 is over the page's cap
    page.get_by_text("this lesson's page allows at most 50000").first.wait_for(timeout=30_000)

    type_into(text_box(page, "actions"), "-3, x, 3")
    message = page.get_by_text("is not a comma-separated list of numbers")
    message.wait_for(timeout=30_000)

    type_into(text_box(page, "actions"), "-3, 0, 7")
    page.get_by_text("actions must lie in [-3, 3] for pendulum, got [7.0] — kept the previous value; the previous "
                     "run goes on").first.wait_for(timeout=30_000)

    assert session.run is run and session.runs_started == 2 and readout(page, "recording") == recording
    assert run.summary["converged"] and len(read_recording(run.recording)["/convergence/delta"]) >= 1
    assert readout(page, "state") == "converged" and session.thread.is_alive()
    type_into(text_box(page, "tolerance"), "-1")  # a number box with a bound below
    page.get_by_text("tolerance [algorithm.tol]: must lie in [0, 1e+06] on this page (got -1").first.wait_for(
        timeout=30_000)
    assert session.run is run
    type_into(number_box(page, "γ (discount)"), "1.5")  # beyond the slider, typed into its number box
    page.get_by_text("γ (discount): must lie in [0.5, 0.999] (got 1.5); kept 0.98").first.wait_for(timeout=30_000)
    type_into(number_box(page, "γ (discount)"), "0.97")  # and a good value still works afterwards
    wait_until(lambda: readout(page, "gamma") == "0.97", what="a run after the bad input")
    assert session.config.algorithm.tol == 1e-5  # the bad tolerance never reached a run


def test_closing_a_tab_stops_its_worker_and_finalizes_its_recording(app, open_tab):
    context, page, session = open_tab()
    type_into(number_box(page, "γ (discount)"), "0.999")  # a long run, still going when the tab closes
    wait_until(lambda: session.run.config.gamma == 0.999 and session.run.last and session.run.last.k >= 5,
               what="the long run to make a few iterates")
    run = session.run
    context.close()
    wait_until(lambda: session.closed.is_set(), what="the session to stop")
    assert not session.thread.is_alive()
    assert session.client.client_id not in app.sessions
    assert run.summary is not None and (run.out_dir / "summary.json").exists()  # written before the tab's end
    assert not any(t.name == session.thread.name for t in threading.enumerate())
    data = read_recording(run.recording)  # finalized: readable with every iterate so far
    assert run.summary["interrupted"] and not run.summary["converged"] and run.summary["iterations"] >= 5
    assert sum(b.num_rows for b in data["/convergence/delta"]) == run.summary["iterations"]


def test_picking_a_lesson_loads_its_narrative_controls_and_view(app, open_tab):
    _, page, session = open_tab()
    choose(page, "lesson", "cleaning-robot-q-iteration")
    wait_until(lambda: session.lesson.id == "cleaning-robot-q-iteration" and getattr(session.run, "summary", None),
               what="the cleaning-robot run to finish")
    # the lecture's table, row ℓ = 4: Q(3, left); Q(3, right) = 0.625; 2.5
    table = page.locator("#q-table")
    wait_until(lambda: table.count() and "0.625; 2.5" in table.inner_text(), what="the Q table")
    assert readout(page, "gamma") == "0.5" and number_box(page, "γ (discount)").input_value() == "0.5"
    assert number_box(page, "grid alpha").count() == 0  # the pendulum's controls are gone
    page.get_by_role("tab", name="Lesson").click()
    narrative = page.locator(".lab-narrative")
    narrative.get_by_text("Q-iteration on the cleaning robot").first.wait_for(timeout=30_000)
    assert narrative.locator("math").count() >= 3 and "$" not in narrative.inner_text()


def test_view_shows_q_of_one_action_and_the_basis_centers(app, open_tab):
    _, page, session = open_tab()
    choose(page, "surface", "Q(x, u = -3)")
    legend = page.locator(".legend-label")  # the legend names what the surface shows
    wait_until(lambda: legend.count() and legend.inner_text() == "Q(x, u = -3)", what="the legend of Q(·, −3)")
    page.get_by_text("basis centers").click()
    wait_until(lambda: "/policy/centers" in session.view.nodes, what="the centers on the policy map")
    assert len(session.view.nodes["/policy/centers"].points) == 41 * 21


def test_the_exact_reference_shows_the_error_against_its_bound_and_where_the_policies_differ(app, open_tab):
    from test_page_pictures import missing_series

    from lab.ui.views.exact_panel import BOUND_COLOR, ERROR_COLOR, RETURN_COLOR
    from lab.ui.views.state_space import ERROR_COLOURED

    _, page, session = open_tab()
    page.get_by_text("compare with the exact Q*").click()
    wait_until(lambda: session.run.config.evaluation.reference and session.run.summary is not None, timeout=120,
               what="the run measured against the exact Q* (computed once: about 3 s)")
    table = page.locator("#reference-readout")
    wait_until(lambda: "sub-optimality" in table.inner_text(), what="the final readouts")
    text = table.inner_text()
    final = session.run.summary["reference"]
    assert "401 × 201" in text and "vacuous" in text  # 41 × 21: 2ε/(1 − γ) = 26 661 > any gap between returns
    assert final["bound_q_vacuous"] and final["error_q"] <= final["bound_q"]
    wait_until(lambda: not missing_series(page, "reference-chart", {"error": ERROR_COLOR, "bound": BOUND_COLOR}),
               what="the error and its bound drawn in the chart")
    wait_until(lambda: not missing_series(page, "reference-return-chart", {"greedy": RETURN_COLOR,
                                                                           "exact": BOUND_COLOR}),
               what="the greedy policy's return beside the exact one's")
    choose(page, "surface", ERROR_COLOURED)
    choose(page, "mark on the map", "greedy ≠ exact")
    legend = page.locator(".legend-label")
    wait_until(lambda: legend.count() and legend.first.inner_text() == "colour: |V̂ − V*|",
               what="the error colouring")
    note = page.locator("#differs-note")
    wait_until(lambda: note.count() and "%" in note.inner_text(), what="the share of the map where the policies differ")
    page.get_by_role("button", name="Refine the grid: error against N").click()
    text = page.locator("#consistency-text")
    wait_until(lambda: text.count() and "measured order" in text.inner_text(), timeout=120,
               what="the error against N from five grids (a worker's job)")
    assert "p = -0.49" in text.inner_text()  # ‖V̂ − V*‖∞ ≈ C·N^-0.49 from 11 × 7 to 161 × 81 (test_exact: the order)
    wait_until(lambda: not missing_series(page, "consistency-chart", {"error": ERROR_COLOR, "fit": BOUND_COLOR}),
               what="the log-log chart drawn")
    ARTIFACTS.mkdir(exist_ok=True)
    page.screenshot(path=str(ARTIFACTS / "page-exact-reference.png"))
    page.locator("svg#reference-chart").first.evaluate("e => e.scrollIntoView({block: 'center'})")
    page.screenshot(path=str(ARTIFACTS / "page-exact-reference-panel.png"))


def test_the_timeline_recalls_a_recorded_snapshot_and_a_pinned_run_is_drawn_beside_the_next(app, open_tab):
    from test_page_pictures import missing_series

    from lab.runs.recording import read_tensors
    from lab.ui.plots import PINNED_COLOR
    from lab.ui.views.state_space import PINNED_SURFACE

    _, page, session = open_tab()
    run = session.run
    type_into(number_box(page, "recall snapshot"), "5")  # the sixth snapshot: iterations 1, 2, 3, 4, 6, 9, …
    wait_until(lambda: session.view.drawn.endswith("· iteration 9"), what="the recalled iterate drawn")
    recalled = session.view.shown_iterate(run)
    wait_until(lambda: run.summary is not None, what="the run's files")
    recorded = read_tensors(run.recording, "/snapshots/theta")
    assert recalled.k == 9 and np.array_equal(recalled.theta, recorded[9])  # θ as the .rrd holds it at iterate 9
    recall_text = page.locator("#recall-text")
    wait_until(lambda: "iteration 9" in recall_text.inner_text(), what="the recall text naming iteration 9")
    assert not np.array_equal(recorded[9], recorded[max(recorded)])
    type_into(number_box(page, "recall snapshot"), str(len(recorded)))  # back to the right end: the latest
    wait_until(lambda: session.view.drawn.endswith(f"· iteration {run.last.k}"), what="the latest iterate again")

    page.get_by_role("button", name="Pin this run").click()
    wait_until(lambda: session.pinned is run, what="the run pinned")
    type_into(number_box(page, "γ (discount)"), "0.95")
    wait_until(lambda: readout(page, "gamma") == "0.95" and readout(page, "state") == "converged",
               what="the next run (γ = 0.95) to converge")
    wait_until(lambda: not missing_series(page, "delta-chart", {"δ": "#3b6fd4", "pinned": PINNED_COLOR}),
               what="δ of both runs in the chart")
    choose(page, "surface", PINNED_SURFACE)
    choose(page, "mark on the map", "greedy ≠ pinned run")
    note = page.locator("#differs-note")
    wait_until(lambda: note.count() and "pinned run's" in note.inner_text(), what="the maps compared")
    assert "γ = 0.98" in page.locator("#pinned-run").inner_text()
    ARTIFACTS.mkdir(exist_ok=True)
    page.screenshot(path=str(ARTIFACTS / "page-pinned-run.png"))


def test_avi_vs_api_compares_the_two_methods_against_the_exact_q(app, open_tab):
    from test_page_pictures import missing_series

    from lab.ui.plots import PINNED_COLOR
    from lab.ui.views.exact_panel import ERROR_COLOR

    _, page, session = open_tab()
    choose(page, "lesson", "avi-vs-api")
    wait_until(lambda: session.lesson.id == "avi-vs-api" and getattr(session.run, "summary", None),
               timeout=120, what="LSPI measured against the exact Q*")
    page.get_by_role("button", name="Pin this run").click()
    wait_until(lambda: session.pinned is not None, what="LSPI pinned")
    choose(page, "method", "fitted_q_iteration")
    wait_until(lambda: session.run.config.algorithm.name == "fitted_q_iteration"
               and getattr(session.run, "summary", None), timeout=120, what="fitted Q-iteration's run")
    table = page.locator("#runs-compared")
    wait_until(lambda: table.count() and "fitted_q_iteration" in table.inner_text(), what="the table of both")
    rows = table.locator("tr")
    assert rows.count() == 3 and "lspi" in table.inner_text()
    lspi, fqi = (rows.nth(i).locator("td") for i in (1, 2))
    assert lspi.nth(3).inner_text() == "9" and fqi.nth(3).inner_text() == "400"
    assert lspi.nth(7).inner_text() == "0"  # no greedy action changed in LSPI's last iteration: it settled
    wait_until(lambda: not missing_series(page, "reference-chart", {"FQI": ERROR_COLOR, "LSPI": PINNED_COLOR}),
               what="both methods' distance to V* in the chart")
    page.locator("#runs-compared").evaluate("e => e.scrollIntoView({block: 'center'})")
    ARTIFACTS.mkdir(exist_ok=True)
    page.screenshot(path=str(ARTIFACTS / "page-avi-vs-api.png"))


def test_an_algorithm_that_fails_mid_run_is_reported_and_the_session_lives_on(app, open_tab):
    _, page, session = open_tab()
    type_into(number_box(page, "γ (discount)"), "0.901")  # tests/faults.py: this run fails at its third iterate
    page.get_by_text("the algorithm stopped: singular matrix (injected)").wait_for(timeout=30_000)
    run = session.run
    wait_until(lambda: run.summary is not None, what="the failed run's files, written by its worker")
    assert run.summary["interrupted"] and not run.converged and run.summary["iterations"] == 2
    assert session.thread.is_alive()
    wait_until(lambda: readout(page, "state") == "stopped (error)", what="the readout to say the run failed")
    type_into(number_box(page, "γ (discount)"), "0.95")  # the session still runs new experiments
    wait_until(lambda: readout(page, "gamma") == "0.95" and readout(page, "state") == "converged", what="a good run")


def test_scalar_lesson_says_when_the_discounted_optimal_gain_stops_stabilizing(app, open_tab):
    _, page, session = open_tab()
    choose(page, "lesson", "scalar-lqr-discount")
    warning = page.locator("#lqr-warning")
    wait_until(lambda: warning.count() and "stabilizes the plant" in warning.inner_text(), what="the γ = 0.9 verdict")
    chart = page.locator("#lqr-cost-chart")
    assert chart.locator("rect.band").count() == 2 and chart.locator("circle.marker").count() == 2  # J = ∞; k*, your k
    type_into(number_box(page, "γ (discount)"), "0.2")
    wait_until(lambda: "does not stabilize" in warning.inner_text(), what="the γ = 0.2 warning")
    # the page's numbers are the closed form's: k* = 0.1337 at γ = 0.2, |a − b k*| = 1.033
    assert "k* = 0.134" in warning.inner_text() and "1.033" in warning.inner_text()
    assert "NOT stabilizing" in page.locator("#lqr-status").inner_text()
    type_into(number_box(page, "your gain k"), "1.5")
    own = page.locator("#lqr-own")
    wait_until(lambda: "your k = 1.50" in own.inner_text() and "(stable)" in own.inner_text(), what="your gain's verdict")
    type_into(number_box(page, "γ (discount)"), "0.3")
    wait_until(lambda: "stabilizes the plant" in warning.inner_text(), what="γ = 0.3, above the 0.278 threshold")


def test_q_learning_without_noise_is_refused_and_the_converged_run_goes_on(app, open_tab):
    _, page, session = open_tab()
    choose(page, "lesson", "aircraft-q-learning")
    wait_until(lambda: getattr(session.run, "lesson_id", None) == "aircraft-q-learning" and session.run.converged
               and readout(page, "k") == str(session.run.last.k), timeout=90, what="Q-learning to converge on the page")
    good = session.run
    assert float(readout(page, "gain-error")) < 0.01
    assert page.locator("#lqr-K").count() and page.locator("#lqr-eigenvalues circle.eig").count() == 5
    type_into(number_box(page, "exploration noise σ"), "0")
    page.get_by_text("not persistently exciting").first.wait_for(timeout=30_000)
    assert session.run is good and readout(page, "state") == "converged"
    assert good.summary is not None and good.recording.exists()
    type_into(number_box(page, "exploration noise σ"), "0.01")
    wait_until(lambda: session.run is not good and readout(page, "state") == "converged", what="the new run")


def test_pendulum_balance_shows_the_region_of_attraction_and_saturation(app, open_tab):
    _, page, session = open_tab()
    choose(page, "lesson", "pendulum-lqr-balance")
    roa = page.locator("#roa-readout")
    wait_until(lambda: roa.count() and "fuzzy Q-iteration" in roa.inner_text(), timeout=90, what="the ROA maps")
    assert "/roa/map" in session.view.nodes and "/policy/map" in session.view.nodes
    saturation = page.locator("#saturation-readout")
    wait_until(lambda: saturation.count() and "held upright" in saturation.inner_text(), what="the small-angle verdict")
    type_into(number_box(page, "start alpha"), "1.2")
    wait_until(lambda: "falls" in saturation.inner_text(), what="the large-angle verdict")
    type_into(number_box(page, "gain scale s"), "0.5")
    wait_until(lambda: readout(page, "rho") != "0.9584", what="the scaled gain's eigenvalues")
    assert session.run.config.lqr.gain_scale == 0.5


def test_q_learning_page_learns_live_with_a_learning_curve_and_the_episode_replayed(app, open_tab):
    _, page, session = open_tab()
    choose(page, "lesson", "pendulum-q-learning")
    wait_until(lambda: getattr(session.run, "lesson_id", None) == "pendulum-q-learning" and session.run.last is not None
               and session.run.last.k >= 3, what="a few episodes")
    samples = lambda: int(readout(page, "samples").replace(",", ""))  # noqa: E731
    first = samples()
    wait_until(lambda: samples() > first, what="the sample counter to grow")
    assert samples() % 600 == 0  # whole 3-s episodes of 600 steps
    assert float(readout(page, "reference")) < -1500  # fuzzy Q-iteration's return over the same starts
    view = session.view
    page.get_by_text("animate plant").click()  # the test server starts with animation off
    wait_until(lambda: view.replay_of is not None and "/policy/trajectory" in view.nodes, what="an episode replayed")
    page.get_by_text("animate plant").click()
    curve = view.curve.plot.data
    assert len(curve[0]) >= 3 and np.all(np.isfinite(curve[1])) and np.allclose(curve[3], curve[3][0])
    page.get_by_role("button", name="Pause").click()
    wait_until(lambda: not session.playing, what="pause")
    k = session.run.last.k
    page.get_by_role("button", name="Step").click()
    wait_until(lambda: session.run.last.k == k + 1, what="one more episode")


def test_actor_critic_page_shows_the_critic_and_the_actor_within_the_bounds(app, open_tab):
    _, page, session = open_tab()
    choose(page, "lesson", "pendulum-actor-critic")
    wait_until(lambda: getattr(session.run, "lesson_id", None) == "pendulum-actor-critic" and session.run.last is not None
               and session.run.last.k >= 2, what="a few episodes")
    actor = page.locator("#actor-range")
    wait_until(lambda: actor.count() and "V" in actor.inner_text(), what="the actor map's legend")
    lo, hi = (float(v) for v in actor.inner_text().split(":")[1].replace("V", "").split("…"))
    assert -3.0 <= lo <= hi <= 3.0
    assert "/surface" in session.view.nodes and "/policy/map" in session.view.nodes
    assert readout(page, "rates") == "1, 0.02, 3"


def test_reinforce_page_shows_the_learned_gain_beside_the_lqr_gain(app, open_tab):
    _, page, session = open_tab()
    choose(page, "lesson", "reinforce-lqr")
    learned = page.locator("#lqr-learned")
    wait_until(lambda: getattr(session.run, "lesson_id", None) == "reinforce-lqr" and session.run.last is not None
               and session.run.last.k >= 20 and learned.count(), what="20 REINFORCE iterations")
    text = learned.inner_text()
    k = float(text.split("k = ")[1].split(",")[0])
    assert "discounted LQR k* = 0.8720" in text and abs(k - 0.872) < 0.3
    assert page.locator("#lqr-cost-chart circle.marker").count() == 2  # k* and k_j (no own k in this lesson)


def test_quadrotor_page_flies_to_a_moved_target_and_the_push_button_kicks_it(app, open_tab):
    _, page, session = open_tab()
    choose(page, "lesson", "quadrotor-lqr-hover")
    wait_until(lambda: getattr(session.run, "lesson_id", None) == "quadrotor-lqr-hover" and session.run.summary is not None,
               what="the hover gain")
    view = session.view
    page.get_by_text("animate plant").click()
    session.post(lambda: view._move_target(np.array([-1.4, 0, 0.45]) + view.scale * np.array([0.2, 0.1, 0.1])))
    readout_ = page.locator("#flight-readout")
    wait_until(lambda: readout_.count() and "target (0.20, 0.10, 0.10)" in readout_.inner_text(), what="the new target")
    distance = lambda: float(readout_.inner_text().split("distance ")[1].split(" cm")[0])  # noqa: E731
    wait_until(lambda: distance() < 1.0, timeout=90, what="the quadrotor at the target")
    page.get_by_role("button", name="push it").click()
    wait_until(lambda: distance() > 1.0, what="the push")
    wait_until(lambda: distance() < 1.0, timeout=90, what="the recovery")
    page.get_by_text("animate plant").click()


def test_acrobot_reward_designs_and_the_energy_baseline_fill_the_comparison_table(app, open_tab):
    _, page, session = open_tab()
    choose(page, "lesson", "acrobot-reward-design")
    table = page.locator("#design-table")
    wait_until(lambda: table.count() and "height" in table.inner_text(), timeout=120, what="the height design's row")
    choose(page, "reward design", "linf")
    wait_until(lambda: "linf" in table.inner_text(), timeout=120, what="the ℓ∞ design's row")
    assert table.locator("tr").count() == 3  # header + two designs
    assert readout(page, "first-above").endswith(" s")
    choose(page, "slice: up", "theta1_dot")
    wait_until(lambda: session.view.cut is not None and session.view.cut.axes == (0, 2), what="the new slice")
    wait_until(lambda: session.view.shown_k is not None, what="the slice drawn")
    # the classical baseline, in the same lesson: its row, when the LQR took over, its energy surface and motor
    choose(page, "method", "energy_swing_up")
    wait_until(lambda: "energy + LQR" in table.inner_text(), timeout=60, what="the baseline's row")
    assert table.locator("tr").count() == 4
    row = table.locator("tr", has_text="energy + LQR").inner_text()
    assert "|τ| ≤ 10 N m" in row and "98.0 %" in row
    assert readout(page, "caught") == "2.0 s"
    wait_until(lambda: session.view.shown_k is not None, what="the baseline drawn")
    assert page.get_by_text("E − E_top, J").count() and session.view.surface_choice.value == "E − E_top"
    assert tuple(session.view.plant_scene.sim.model.actuator("elbow").ctrlrange) == (-10.0, 10.0)
    choose(page, "method", "fuzzy_q_iteration")  # back to learning: the Q surfaces and the 1-N m motor again
    wait_until(lambda: session.view.surface_choice.value == "V = max_u Q", what="the Q surface back")
    assert tuple(session.view.plant_scene.sim.model.actuator("elbow").ctrlrange) == (-1.0, 1.0)


def test_number_boxes_take_what_people_type(app, open_tab):
    _, page, session = open_tab()
    first = session.run
    type_into(text_box(page, "tolerance"), "1e-4")  # scientific notation: the browser's number box made this −14
    wait_until(lambda: session.config.algorithm.tol == 1e-4 and session.run is not first, what="the 1e-4 run")
    run = session.run
    for typed, says in [("-2.5E3", "tolerance [algorithm.tol]: must lie in [0, 1e+06] on this page (got -2500"),
                        ("abc", "tolerance: 'abc' is not a number"),
                        ("", "tolerance: empty: type a number"),
                        ("0.5.5", "tolerance: '0.5.5' is not a number")]:
        type_into(text_box(page, "tolerance"), typed)
        page.get_by_text(says).first.wait_for(timeout=30_000)
    type_into(number_box(page, "γ (discount)"), "0.3")  # below the slider's minimum, typed into its box
    page.get_by_text("γ (discount): must lie in [0.5, 0.999] (got 0.3); kept 0.98").first.wait_for(timeout=30_000)
    ARTIFACTS.mkdir(exist_ok=True)
    page.screenshot(path=str(ARTIFACTS / "number-boxes.png"))
    assert session.run is run and session.config.algorithm.tol == 1e-4 and session.config.gamma == 0.98
    type_into(number_box(page, "γ (discount)"), "0.95")  # the refused values are not merged into the next change
    wait_until(lambda: session.config.gamma == 0.95, what="the γ = 0.95 run")
    assert session.config.algorithm.tol == 1e-4
