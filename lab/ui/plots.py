"""A live chart in the panel: an `svg.Chart` in a `gui.add_html`, redrawn only when its data change."""

import time
from dataclasses import dataclass

import numpy as np

from lab.charts import svg

PINNED_COLOR = "#7f8c8d"  # a pinned run's curves, dashed beside the current run's
MAX_PLOT_POINTS = 1000  # points sent per series: a chart is a few hundred pixels wide
# A chart panel's width: at 1440 × 900 it and the controls take 77 % of the window, and the canvas keeps 336 px
# (a notification of the page's, at the canvas's top left, then covers neither panel).
CHART_PANEL_PX = 720
WIDE_CHART = (560, 210)  # a chart panel's chart in SVG units: ~1.25 px per unit there, its text ~12.5 px
CHART_PERIOD_S = 0.2  # while a run goes on, a chart (re-sent whole) is redrawn at most 5 times a second


@dataclass(frozen=True)
class Series:
    label: str
    color: str
    width: float = 1.6
    dash: str = ""


def decimated(x: np.ndarray, *ys: np.ndarray, points: int = MAX_PLOT_POINTS) -> tuple[np.ndarray, ...]:
    """At most `points` evenly spaced samples of a series (the first and the last kept): what a chart can show."""
    n = len(x)
    if n <= points:
        return (x, *ys)
    keep = np.unique(np.linspace(0, n - 1, points).round().astype(int))
    return (x[keep], *(y[keep] for y in ys))


class Plot:
    """`set(x, y₁, y₂, …)` draws one line per series; `data` holds what was drawn (decimated)."""

    def __init__(self, gui, id: str, title: str, xlabel: str, ylabel: str, series: list[Series], log_y: bool = False,
                 x_integer: bool = False, empty_text: str = "no data yet", size: tuple[int, int] = (svg.W, svg.H)):
        self.id, self.title, self.xlabel, self.ylabel, self.series = id, title, xlabel, ylabel, list(series)
        self.size = size  # in SVG units: a wide panel's charts are wider, their text the same size
        self.log_y, self.x_integer, self.empty_text = log_y, x_integer, empty_text
        self.data: tuple[np.ndarray, ...] = (np.zeros(0),) * (len(self.series) + 1)
        self._html = self._render()
        self.handle = gui.add_html(self._html)

    def set(self, x, *ys) -> None:
        if len(ys) != len(self.series):
            raise ValueError(f"plot {self.id}: {len(self.series)} series, got {len(ys)}")
        self.data = decimated(np.asarray(x, float), *(np.asarray(y, float) for y in ys))
        content = self._render()
        if content != self._html:
            self._html = content
            self.handle.content = content

    def _render(self) -> str:
        x, *ys = self.data
        lines = [svg.Line(x, y, s.color, s.label, s.dash, s.width) for s, y in zip(self.series, ys)]
        return svg.Chart(None, None, self.title, self.xlabel, self.ylabel, lines=lines, id=self.id, log_y=self.log_y,
                         x_integer=self.x_integer, empty_text=self.empty_text, width=self.size[0],
                         height=self.size[1]).svg()

    @property
    def visible(self) -> bool:
        return self.handle.visible

    @visible.setter
    def visible(self, value: bool) -> None:
        self.handle.visible = value


def chart_panel(gui):
    """A panel docked at the window's left edge, `CHART_PANEL_PX` wide: where a page whose charts are what it shows
    (no scene to speak of) puts them, `WIDE_CHART` in size, beside its controls."""
    panel = gui.add_panel()
    panel.dock_left()
    panel.set_width(CHART_PANEL_PX)
    return panel


class Redraw:
    """When charts of a run's history are due: the history grew, and CHART_PERIOD_S has passed since the last
    redraw of the same run (a chart is re-sent whole); at once for a new run and for one that has ended."""

    def __init__(self):
        self.drawn, self.at = None, 0.0

    def due(self, run) -> bool:
        key, now = (id(run), len(run.history)), time.monotonic()
        if key == self.drawn:
            return False
        if self.drawn is not None and self.drawn[0] == key[0] and not run.stopped and now - self.at < CHART_PERIOD_S:
            return False
        self.drawn, self.at = key, now
        return True


def aligned(*series: list[tuple[float, float]], log: bool = False) -> tuple[np.ndarray, ...]:
    """Series of (x, y) on one x axis (the union of their x): each through its own points, read between them along
    the straight line the chart draws (linear in y, or in log y for a log axis), NaN outside its own range of x."""
    x = np.unique(np.array([k for one in series for k, _ in one], float))
    out = []
    for one in series:
        y = np.full(len(x), np.nan)
        if one:
            ks, ys = np.array(sorted(one), float).T
            inside = (x >= ks[0]) & (x <= ks[-1])
            y[inside] = np.exp(np.interp(x[inside], ks, np.log(ys))) if log else np.interp(x[inside], ks, ys)
        out.append(y)
    return (x, *out)
