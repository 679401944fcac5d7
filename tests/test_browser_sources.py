"""The course's published numbers on the page, in a real browser: the Lab tab's "source vs this run" table
(published, this run, the difference and its verdict) and the Lesson tab's source panel, for the aircraft's
Riccati solution, the Rosenbrock errors and the wheeled pendulum's Table 1."""

from pathlib import Path

import pytest
from browser import choose, readout, wait_until

pytestmark = [pytest.mark.browser, pytest.mark.slow]
ARTIFACTS = Path(__file__).resolve().parent.parent / "test-artifacts"


def source_rows(page) -> list[list[str]]:
    rows = page.locator("#source-table tr.source-row")
    return [[c.strip() for c in rows.nth(i).locator("td").all_inner_texts()] for i in range(rows.count())]


def open_lesson(page, session, lesson_id: str, done: bool = True) -> None:
    choose(page, "lesson", lesson_id)
    wait_until(lambda: getattr(session.run, "lesson_id", None) == lesson_id, what=f"the lesson {lesson_id}")
    if done:
        wait_until(lambda: session.run.summary is not None, timeout=180, what=f"{lesson_id}'s run to end")
        wait_until(lambda: "when the run ends" not in page.locator("#source-table").inner_text(),
                   what="the run's values in the source table")


def test_the_aircraft_page_holds_the_riccati_solution_against_the_published_one(own_tab):
    page, session = own_tab
    open_lesson(page, session, "aircraft-riccati")
    (P, L) = source_rows(page)
    assert P[0].startswith("Riccati solution P") and P[1] == "5 × 5 matrix" and P[2] == "5 × 5 matrix"
    assert P[3].startswith("max |Δ| = 4.94e-5 ✓") and L[3].startswith("max |Δ| = 3.28e-5 ✓")
    box = page.locator("#source-table").bounding_box()
    assert box["width"] > 300 and box["height"] > 80  # a table a learner can read, not a collapsed cell
    page.locator("#source-table details").first.click()  # both matrices in full
    full = page.locator("#source-table details").first.inner_text()
    assert "55.8348" in full and "55.83" in full
    ARTIFACTS.mkdir(exist_ok=True)
    page.locator("#source-table").scroll_into_view_if_needed()
    page.screenshot(path=str(ARTIFACTS / "page-source-aircraft.png"))
    page.get_by_role("tab", name="Lesson").click()
    panel = page.locator("#source-panel")
    wait_until(lambda: panel.is_visible(), what="the Lesson tab's source panel")
    text = panel.inner_text()
    assert "What the source publishes" in text and "Lewis" in text and "−4.1136" in text and "25.3586" in text
    page.get_by_role("tab", name="Lab").click()


def test_the_rosenbrock_page_shows_the_medians_beside_the_published_errors(own_tab):
    page, session = own_tab
    open_lesson(page, session, "rosenbrock-approximation")
    rbf, interpolation = source_rows(page)
    assert rbf[1] == "5399" and interpolation[1] == "4175"
    assert "✓" in rbf[3] and "✓" in interpolation[3]
    assert float(interpolation[2].replace("−", "-")) < float(rbf[2])  # the source's order
    table = page.locator("#mse-table").inner_text()
    assert "median over 20 draws" in table and "range over the draws" in table


def test_the_wheeled_page_shows_table_one_before_its_run_ends(own_tab):
    page, session = own_tab
    open_lesson(page, session, "wheeled-pendulum-lqr-optsf-nfq", done=False)
    wait_until(lambda: page.locator("#source-table").count() > 0, what="the source table")
    rows = source_rows(page)
    assert [r[0].split(" for ")[0] for r in rows] == ["Table 1, J_LQR", "Table 1, J_optSF", "Table 1, J_optSF",
                                                      "Table 1, J_NFQ"]
    assert rows[0][1] == "[1.047, 7.329, 0.578, 3.122, 7.644, 30.916, —]" and rows[0][2] == "when the run ends"
    notes = page.locator("#source-table tr.source-note").all_inner_texts()
    assert any("about 1 more per millisecond of hold" in n for n in notes)
    assert any("Not reproduced" in n for n in notes)
    ARTIFACTS.mkdir(exist_ok=True)
    page.locator("#source-table").scroll_into_view_if_needed()
    page.screenshot(path=str(ARTIFACTS / "page-source-wheeled.png"))
    assert readout(page, "state") in ("running", "paused", "stopped (max_iter)", "converged", "done")
