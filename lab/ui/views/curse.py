"""The curse-of-dimensionality lesson's view: the study's rows as a table, and what a sweep costs (time, memory)
against the number of grid points, per plant, on log-log axes; the LQR row beside them."""

import html

import numpy as np

from lab.charts import svg
from lab.ui.plots import WIDE_CHART, Plot, Series, aligned
from lab.ui.views.base import View

PLANT_COLORS = {"pendulum": "#3b6fd4", "cartpole": "#27ae60", "acrobot": "#8e44ad"}
COMPUTED_COLOR = "#c0392b"


class CurseView(View):
    scene_box = ((-1.0, -0.5, 0.0), (1.0, 0.5, 0.5))
    every_iterate = True  # a row per iterate
    session_plots = ()
    finished_word = "done"

    def __init__(self, session, lesson, config):
        super().__init__(session, lesson, config)
        gui = self.client.gui
        with self.chart_panel("The grids, measured and computed"):
            series = [Series(name, color, 2.0) for name, color in PLANT_COLORS.items()]
            series.append(Series(f"{config.system} (computed)", COMPUTED_COLOR, 2.0, "6 4"))
            self.time_plot = Plot(gui, "sweep-chart", "one sweep (log-log)", "log₁₀ grid points N^d", "ms per sweep",
                                  series, log_y=True, empty_text="no grid measured yet", size=WIDE_CHART)
            # The cart-pole and the acrobot (4-D, 3 actions) have the same Φ′ on the same grid: the acrobot's line,
            # drawn last, is dotted so that the cart-pole's shows through it.
            memory = [Series(s.label, s.color, s.width, "2 3") if s.label == "acrobot" else s for s in series]
            self.memory_plot = Plot(gui, "memory-chart", "the transition model Φ′ (log-log)", "log₁₀ grid points N^d",
                                    "MiB", memory, log_y=True, empty_text="no grid measured yet",
                                    size=WIDE_CHART)
            self.table = gui.add_html("")
        self.rows: list = []

    def progress_rows(self, run) -> list[tuple[str, str, str]]:
        return [("rows of the study", "readout-k", str(len(run.history)))]

    def on_run(self, run) -> None:
        super().on_run(run)
        self.rows = []
        self._draw()

    def on_iterate(self, it) -> None:
        self.rows.append((it.label, dict(it.diagnostics)))
        self._draw()
        self.drawn = f"run {self.run.recording.parent.name.rsplit('-', 1)[-1]} · {len(self.rows)} rows"

    def _series(self, key: str) -> list[list[tuple[float, float]]]:
        names = [*PLANT_COLORS, "computed"]
        out: dict[str, list] = {name: [] for name in names}
        for label, d in self.rows:
            if not d.get("points") or d.get("source"):
                continue  # the LQR row (no grid); the source's 14-D example (another plant: in the table only)
            name = label.split(" ")[0] if d["measured"] else "computed"
            out.setdefault(name, []).append((float(np.log10(d["points"])), float(d[key])))
        return [out[name] for name in names]

    def _draw(self) -> None:
        self.time_plot.set(*aligned(*self._series("sweep_ms"), log=True))
        self.memory_plot.set(*aligned(*self._series("memory_mb"), log=True))
        head = ("row", "points N^d", "actions", "weights per row 2^d", "Φ′ MiB", "ms per sweep", "")
        body = "".join(
            "<tr>" + "".join(f"<td>{html.escape(v)}</td>" for v in (
                label, "–" if not d.get("points") else svg.number(d["points"], 4), str(d["actions"]),
                str(d.get("weights_per_row", "–")), svg.number(d["memory_mb"], 4), svg.number(d["sweep_ms"], 4),
                "measured" if d["measured"] else "computed")) + "</tr>"
            for label, d in self.rows)
        self.table.content = ('<table id="study-table" style="font-size:13px"><tr>'
                              + "".join(f"<th>{html.escape(h)}</th>" for h in head) + f"</tr>{body}</table>")
