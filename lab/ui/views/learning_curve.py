"""The learning curve, a part of the online learners' views: the return of each episode, its moving mean, and a
reference return as a dashed line."""

import numpy as np

from lab.ui.plots import Plot, Redraw, Series

MOVING_AVERAGE = 20
TRIAL_COLOR = "#c0392b"


def moving_mean(r: np.ndarray, window: int = MOVING_AVERAGE) -> np.ndarray:
    """The mean of the last `window` values at each index (of fewer at the start)."""
    c = np.cumsum(np.concatenate([[0.0], r]))
    lo = np.maximum(0, np.arange(len(r)) + 1 - window)
    return (c[1:] - c[lo]) / (np.arange(1, len(r) + 1) - lo)


class LearningCurve:
    """A chart of `run.history`'s episode returns, redrawn at most 5 times a second while the run goes on."""

    def __init__(self, gui, gamma: float, reference_label: str, title: str | None = None,
                 value: str = "episode_return", y_label: str = "return", trial: tuple[str, str] | None = None):
        """`trial`: (history entry, label) of a figure measured every few episodes (e.g. the greedy network's
        steps without exploration), drawn as a step line that holds each value until the next."""
        title = title or f"return per episode (discounted, γ = {gamma:g})"
        series = [Series(y_label, "#9bb7e8", 1.0), Series(f"mean of {MOVING_AVERAGE}", "#1f4fb0", 2.0),
                  Series(reference_label, "#27ae60", 2.0, "6 4")]
        if trial is not None:
            series.append(Series(trial[1], TRIAL_COLOR, 2.0))
        self.plot = Plot(gui, "learning-curve", title, "episode", y_label, series, x_integer=True,
                         empty_text="no episode finished yet")
        self.value, self.trial = value, trial and trial[0]  # the history's entries drawn
        self.redraw = Redraw()

    def update(self, run, reference: float | None) -> None:
        if not self.redraw.due(run):
            return
        r = np.array([e[self.value] for e in run.history], float)
        k = np.arange(1, len(r) + 1, dtype=float)
        lines = [r, moving_mean(r), np.full(len(r), np.nan if reference is None else reference)]
        if self.trial is not None:
            lines.append(held(np.array([e.get(self.trial, np.nan) for e in run.history], float)))
        self.plot.set(k, *lines)


def held(v: np.ndarray) -> np.ndarray:
    """Each NaN replaced by the last value before it (NaN until the first)."""
    index = np.where(np.isnan(v), 0, np.arange(len(v)))
    np.maximum.accumulate(index, out=index)
    return v[index]  # before the first value, index 0: v[0], itself NaN
