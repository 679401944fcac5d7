"""The function-approximation lesson: the target and each fit as surfaces, a table of errors."""

import html

import numpy as np

from lab.charts import svg
from lab.ui import scene as sc
from lab.ui.views.base import ORDER, View


class ApproximationView(View):
    """The true function and each approximator's fit, side by side, with the validation MSE of each."""

    scene_box = ((-3.8, -0.85, 0.0), (3.8, 0.55, 0.55))
    every_iterate = True  # a row (a fitted surface) per iterate
    session_plots = ()
    finished_word = "done"
    caption_height = 0.1

    def progress_rows(self, run) -> list[tuple[str, str, str]]:
        compared = run.config.algorithm.compare
        return [("approximators fitted", "readout-k", f"{len(run.history)} of {len(compared)}")]

    def __init__(self, session, lesson, config):
        super().__init__(session, lesson, config)
        with self.client.gui.add_folder("Validation error", order=ORDER["lesson"]) as folder:
            self.gui.append(folder)
            self.table = self.client.gui.add_html("")
        self.rows = []

    def on_run(self, run) -> None:
        super().on_run(run)
        exp = run.exp
        truth = exp.system(exp.validation_points).reshape(exp.validation_shape)
        self.lo, self.hi = float(truth.min()), float(truth.max())
        for name in list(self.nodes):
            self.drop(name)
        self.rows = []
        self._add_surface(0, "true f", truth, None)
        self._draw_table()

    def _add_surface(self, i: int, label: str, values: np.ndarray, mse: float | None) -> None:
        s = self.client.scene
        x = (i - 2.5) * 1.25
        clipped = np.clip(values, self.lo, self.hi)
        self.put(s.add_mesh_trimesh(f"/fits/{i}", sc.surface_mesh(clipped, self.lo, self.hi), position=(x, 0, 0)))
        self.caption(f"/captions/fits/{i}", label, (x, -0.6, 0))
        if mse is not None:
            self.caption(f"/captions/fits/{i}-mse", f"MSE {svg.number(mse, 3)}", (x, -0.6 - 2.2 * self.caption_height, 0))

    def on_iterate(self, it) -> None:
        exp = self.run.exp
        self._add_surface(it.k, it.label, it.values.reshape(exp.validation_shape), it.delta)
        self.rows.append((it.label, it.delta, it.diagnostics["training_mse"], it.diagnostics))
        self._draw_table()
        self.drawn = f"run {self.run.recording.parent.name.rsplit('-', 1)[-1]} · {len(self.rows)} fitted"

    def _draw_table(self) -> None:
        draws = max([d.get("draws", 1) for *_, d in self.rows] or [1])

        def spread(d: dict) -> str:
            if "median_validation_mse" not in d:
                return ""
            return (f"<td>{svg.number(d['median_validation_mse'], 4)}</td><td>{svg.number(d['min_validation_mse'], 4)}"
                    f" … {svg.number(d['max_validation_mse'], 4)}</td>")

        rows = "".join(f"<tr><td>{html.escape(n)}</td><td>{svg.number(v, 4)}</td><td>{svg.number(t, 4)}</td>{spread(d)}"
                       "</tr>" for n, v, t, d in self.rows)
        extra = f"<th>median over {draws} draws</th><th>range over the draws</th>" if draws > 1 else ""
        self.table.content = ('<table id="mse-table" style="font-size:12px"><tr><th>approximator</th>'
                              f'<th>validation MSE (this draw)</th><th>training MSE</th>{extra}</tr>{rows}</table>'
                              + ('<div style="font-size:11px;color:#555">each approximator fitted on '
                                 f'{draws} random training sets of the same size; the first is the one drawn above'
                                 '</div>' if draws > 1 else ""))
