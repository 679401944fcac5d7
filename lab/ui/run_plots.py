"""The tab's charts of a run's history: δ per iteration, the greedy policy's return, LSPI's changed actions.

Each beside the pinned run's curve (dashed) where it has one; shown only where the run means them.
"""

import numpy as np

from lab.ui.plots import PINNED_COLOR, Plot, Redraw, Series, aligned
from lab.ui.views import ORDER


class RunPlots:
    """The "Plots" folder of the Lab tab and when its charts are redrawn."""

    def __init__(self, gui):
        with gui.add_folder("Plots", order=ORDER["Plots"]) as self.folder:
            self.delta = Plot(gui, "delta-chart", "δ per iteration (log axis)", "iteration", "δ",
                              [Series("δ", "#3b6fd4", 2.0), Series("pinned run", PINNED_COLOR, 1.6, "6 4")],
                              log_y=True, x_integer=True,
                              empty_text="no iteration yet (δ = 0 is not drawn on a log axis)")
            self.returns = Plot(gui, "return-chart", "return of the greedy policy", "iteration", "return",
                                [Series("return", "#c0392b", 2.0), Series("pinned run", PINNED_COLOR, 1.6, "6 4")],
                                x_integer=True, empty_text="no greedy rollout yet")
            self.changes = Plot(gui, "changes-chart", "greedy actions changed per iteration", "iteration",
                                "actions changed", [Series("actions changed", "#8e44ad", 2.0)], x_integer=True)
        self.redraw = Redraw()

    def show_for(self, config, view) -> None:
        """The charts that mean something for this run: the view's, and its algorithm's own (LSPI's greedy actions
        changed; not fitted Q-iteration's); none for an algorithm solved in one step (LQR's Riccati solution has no
        iterations to plot)."""
        spec = config.spec
        shown = {*view.session_plots, *spec.plots} if spec.iterative else set()
        self.delta.visible = "delta" in shown
        self.returns.visible = "return" in shown
        self.changes.visible = "changes" in shown
        self.folder.visible = bool(shown)

    def clear(self) -> None:
        """No curve left of an earlier run; the next draw is at once."""
        self.redraw = Redraw()
        for plot in (self.delta, self.returns, self.changes):
            plot.set(np.zeros(0), *[np.zeros(0)] * len(plot.series))

    def draw(self, run, pinned) -> None:
        """The run's history (and the pinned run's, dashed), when a redraw is due."""
        if run is None or not self.redraw.due(run):
            return
        h, old = run.history, (pinned.history if pinned is not None else [])
        self.delta.set(*aligned([(e["k"], e["delta"]) for e in h], [(e["k"], e["delta"]) for e in old]))
        self.returns.set(*aligned(*[[(e["k"], e["return"]) for e in hist if e.get("return") is not None]
                                    for hist in (h, old)]))
        if self.changes.visible:
            changes = [(e["k"], e["policy_changes"]) for e in h if "policy_changes" in e]
            self.changes.set(np.array([c[0] for c in changes], float), np.array([c[1] for c in changes], float))
