"""Recall: a slider over the snapshot iterates a run kept (lab/runs/runner.py: `Run.snapshots`, θ as recorded in the
.rrd), so that the learner can drag back to iteration 12 and see its surface, policy map and greedy rollout."""

import html


class Timeline:
    """At the right end the run's latest iterate (and it follows the run); dragged back, an earlier snapshot."""

    def __init__(self, gui, guard, on_change):
        self.slider = gui.add_slider("recall snapshot", min=0, max=1, step=1, initial_value=1, disabled=True,
                                     hint="drag back to an earlier snapshot iterate: its surface, policy map and "
                                          "greedy rollout; at the right end, the latest iterate")
        self.text = gui.add_html("")
        self.ks: list[int] = []
        self._described: tuple | None = None
        guard.on_update(self.slider, lambda _: on_change())

    @property
    def handles(self) -> list:
        return [self.slider, self.text]

    @property
    def latest(self) -> bool:
        return int(round(self.slider.value)) >= len(self.ks)

    def restart(self) -> None:
        """A new run: nothing recalled yet, the slider follows it."""
        self.ks = []
        self.slider.max, self.slider.value, self.slider.disabled = 1, 1, True

    def update(self, run) -> None:
        """Take in the snapshots that came since the last frame (a slider at its right end stays there)."""
        ks = sorted(run.snapshots)
        if ks == self.ks:
            return
        following = self.latest
        self.ks = ks
        self.slider.max = max(1, len(ks))
        self.slider.disabled = not ks
        if following:
            self.slider.value = len(ks)

    def shown(self, run):
        """The iterate to draw: the recalled snapshot, or the run's last."""
        v = int(round(self.slider.value))
        return run.last if v >= len(self.ks) else run.snapshots[self.ks[v]]

    def describe(self, run) -> None:
        """The text under the slider, re-sent only when what it says changes (it is asked every frame)."""
        it = self.shown(run)
        key = (id(run), None if it is None else it.k, len(self.ks), self.latest)
        if it is None or key == self._described:
            return
        self._described = key
        if self.latest:
            text = f"showing the latest iterate, {it.k} ({len(self.ks)} snapshots kept)"
        else:
            entry: dict = next((h for h in run.history if h["k"] == it.k), {})
            ret = entry.get("return")
            text = (f"showing snapshot {self.ks.index(it.k) + 1} of {len(self.ks)}: iteration {it.k}"
                    + ("" if ret is None else f", greedy return {ret:.6g}"))
        self.text.content = f'<div id="recall-text" style="font-size:12px">{html.escape(text)}</div>'
