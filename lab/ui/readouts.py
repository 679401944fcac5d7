"""The Run folder's readouts of a tab: the table of the run on the page (its state and why it stopped, the
view's progress and evaluation rows, where it computes, its recording), the published numbers beside the run's
(a lesson that reproduces its source), and the notice of a run that waits for a worker."""

import html
import time

from lab.ui.panels import source as source_panel

WAITING_NOTICE_S = 0.25  # a run not started after this long: the page says it waits for a worker


class RunReadouts:
    """Three HTML elements of the Run folder, each rewritten only when its text changes (a frame is 50 ms)."""

    def __init__(self, gui):
        self.table = gui.add_html("")
        self.source_table = gui.add_html("")
        self.waiting = gui.add_html("")
        self._table_html: str | None = None
        self._source_html: str | None = None
        self._source_of: tuple | None = None  # (run, has its summary) the source table was drawn for

    def clear(self) -> None:
        """Nothing of the previous lesson's run stays: its table, its source table and the waiting notice."""
        self._table_html = self.table.content = ""
        self._source_html = self.source_table.content = ""
        self._source_of = None
        self.waiting.content = ""

    def show(self, run, rows: list[tuple[str, str, str]], lesson) -> None:
        """The run's rows (name, element id, HTML value) as the table, and the lesson's published numbers beside
        the run's once its summary has come (the source table changes only then)."""
        content = '<table style="font-size:12px">' + "".join(
            f'<tr><td>{name}</td><td id="{i}" style="overflow-wrap:anywhere">{v}</td></tr>' for name, i, v in rows
        ) + "</table>"
        if content != self._table_html:
            self._table_html = self.table.content = content
        s = run.summary
        if lesson is not None and lesson.source and self._source_of != (id(run), s is not None):
            self._source_of = (id(run), s is not None)
            table = source_panel.run_table(lesson.source, s.get("source") if s else None)
            if table != self._source_html:
                self._source_html = self.source_table.content = table

    def show_waiting(self, starting) -> None:
        """A run submitted and not started within WAITING_NOTICE_S: the page says that it waits, and for what."""
        text = ""
        if starting is not None and time.monotonic() - starting.at > WAITING_NOTICE_S:
            ahead = starting.run.handle.ahead
            text = (f'<div id="waiting-notice" style="font-size:12px">⏳ waiting for a worker: {ahead} other '
                    f'run{"s" if ahead != 1 else ""} share{"" if ahead != 1 else "s"} it; yours starts after at most '
                    f'one slice of each</div>' if ahead else
                    '<div id="waiting-notice" style="font-size:12px">⏳ starting the run in a worker…</div>')
        if self.waiting.content != text:
            self.waiting.content = text


def run_rows(run, state: str, why: str | None, view, gamma_changed: bool, where: str) -> list[tuple[str, str, str]]:
    """The readout table's rows of a run: its state, why it stopped, the view's rows, what is drawn, the wall
    time, where it computes (while it does) and its recording."""
    s = run.summary
    wall = s["wall_time_s"] if s else time.perf_counter() - run.t0
    rows = [("state", "readout-state", state)]
    rows += [("why it stopped", "readout-stopped-by", html.escape(why))] if why else []
    rows += view.progress_rows(run)
    rows += view.evaluation_rows(run, gamma_changed=gamma_changed)
    rows += view.readout_rows()
    rows += [("drawn", "readout-drawn", html.escape(view.drawn)), ("wall time", "readout-wall", f"{wall:.2f} s"),
             *([("computed on", "readout-worker", where)] if where != "–" else []),
             ("recording", "readout-recording", html.escape(str(run.recording)))]
    return rows
