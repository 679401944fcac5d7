"""The learning curve, a part of the online learners' views: the return of each episode, its moving mean, and a
reference return as a dashed line."""

import numpy as np

from lab.ui.plots import Plot, Redraw, Series

MOVING_AVERAGE = 20


def moving_mean(r: np.ndarray, window: int = MOVING_AVERAGE) -> np.ndarray:
    """The mean of the last `window` values at each index (of fewer at the start)."""
    c = np.cumsum(np.concatenate([[0.0], r]))
    lo = np.maximum(0, np.arange(len(r)) + 1 - window)
    return (c[1:] - c[lo]) / (np.arange(1, len(r) + 1) - lo)


class LearningCurve:
    """A chart of `run.history`'s episode returns, redrawn at most 5 times a second while the run goes on."""

    def __init__(self, gui, gamma: float, reference_label: str, title: str | None = None,
                 value: str = "episode_return", y_label: str = "return"):
        title = title or f"return per episode (discounted, γ = {gamma:g})"
        self.plot = Plot(gui, "learning-curve", title, "episode", y_label,
                         [Series(y_label, "#9bb7e8", 1.0), Series(f"mean of {MOVING_AVERAGE}", "#1f4fb0", 2.0),
                          Series(reference_label, "#27ae60", 2.0, "6 4")],
                         x_integer=True, empty_text="no episode finished yet")
        self.value = value  # the history's entry drawn
        self.redraw = Redraw()

    def update(self, run, reference: float | None) -> None:
        if not self.redraw.due(run):
            return
        r = np.array([e[self.value] for e in run.history], float)
        k = np.arange(1, len(r) + 1, dtype=float)
        self.plot.set(k, r, moving_mean(r), np.full(len(r), np.nan if reference is None else reference))
