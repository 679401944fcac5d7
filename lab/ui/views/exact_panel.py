"""The "Exact reference" panel of the Q-function lessons: the distance of each snapshot to the exact V* against the
theory's bound, and the readouts that say whether the bound tells the learner anything (lab/experiments/exact.py)."""

import html

import numpy as np

from lab.charts import svg
from lab.ui.plots import PINNED_COLOR, Plot, Redraw, Series, aligned

ERROR_COLOR, BOUND_COLOR, RETURN_COLOR = "#d35400", "#555555", "#c0392b"


class ExactReferencePanel:
    def __init__(self, gui, order: int, guard=None, on_consistency=None):
        self.folder = gui.add_folder("Exact reference", order=order)
        self.removed = False
        with self.folder:
            self.readout = gui.add_html("")
            self.chart = Plot(gui, "reference-chart", "distance to the exact V* (log axis)", "iteration",
                              "‖V̂ − V*‖∞", [Series("‖V̂ − V*‖∞", ERROR_COLOR, 2.0),
                                            Series("bound 2ε/(1 − γ)", BOUND_COLOR, 1.6, "6 4"),
                                            Series("pinned run", PINNED_COLOR, 1.6, "2 3")],
                              log_y=True, x_integer=True, empty_text="no snapshot yet")
            self.returns = Plot(gui, "reference-return-chart", "return from the lesson's start", "iteration",
                                "return", [Series("greedy in Q̂", RETURN_COLOR, 2.0),
                                           Series("exact Q*", BOUND_COLOR, 1.6, "6 4")],
                                x_integer=True, empty_text="no greedy rollout yet")
            self.compared = gui.add_html("")
            self.consistency_button = gui.add_button("Refine the grid: error against N",
                                                     hint="run this lesson on a sequence of grids and plot the error "
                                                          "to the exact V* against the number of basis functions N")
            self.consistency_text = gui.add_html("")
            self.consistency = Plot(gui, "consistency-chart", "error to V* as the grid refines (log-log)",
                                    "log₁₀ N (basis functions)", "‖V̂ − V*‖∞",
                                    [Series("‖V̂ − V*‖∞", ERROR_COLOR, 2.0), Series("fit C·N^p", BOUND_COLOR, 1.6,
                                                                                   "6 4")],
                                    log_y=True, empty_text="press the button above")
        if guard is not None and on_consistency is not None:
            guard.on_update(self.consistency_button, lambda _: on_consistency())
        self.folder.visible = False
        self.redraw, self.final_drawn, self.pinned_drawn = Redraw(), None, None
        self.tried: dict[str, tuple] = {}  # a finished run's settings → its row in the table of runs compared

    def remove(self) -> None:
        self.removed = True
        self.folder.remove()

    def consistency_started(self, grids) -> None:
        self.consistency_button.disabled = True
        self.consistency_text.content = ('<div id="consistency-text" style="font-size:12px">computing '
                                         f'{len(grids)} grids in a worker '
                                         f'({html.escape(", ".join(f"{a} × {b}" for a, b in grids))})…</div>')

    def consistency_done(self, result: dict | None, error: str | None) -> None:
        """The job's answer: the errors against log₁₀ N with the fitted line, and the measured order p."""
        if self.removed:
            return
        self.consistency_button.disabled = False
        if result is None:
            self.consistency_text.content = f'<div id="consistency-text">⚠ {html.escape(error or "failed")}</div>'
            return
        n, e, p = np.array(result["sizes"], float), np.array(result["error_v"], float), result["order"]
        fit = np.exp(np.polyval(np.polyfit(np.log(n), np.log(e), 1), np.log(n)))
        self.consistency.set(np.log10(n), e, fit)
        rows = ", ".join(f"{g[0]} × {g[1]}: {svg.number(v, 4)}" for g, v in zip(result["grids"], e))
        trend = "falls" if p < 0 else "does not fall"
        self.consistency_text.content = (f'<div id="consistency-text" style="font-size:12px">measured order '
                                         f'p = {p:.2f}: the error {trend} as N grows ({html.escape(rows)})</div>')

    def update(self, run, pinned=None) -> None:
        data = run.extras.get("exact_reference") if run is not None else None
        self.folder.visible = data is not None
        if data is None:
            return
        final = (run.summary or {}).get("reference")
        due = self.redraw.due(run)
        if not (due or (final is not None and self.final_drawn is not run) or self.pinned_drawn is not pinned):
            return
        self.pinned_drawn = pinned
        if final is not None:
            self.final_drawn = run
            self._compare(run, final)
        snapshots = [h for h in run.history if "error_v" in h]
        pinned_errors = [(h["k"], h["error_v"]) for h in (pinned.history if pinned is not None else [])
                         if "error_v" in h]
        ks, errors, other = aligned([(h["k"], h["error_v"]) for h in snapshots], pinned_errors)
        bound = data["bound_q"]
        self.chart.set(ks, errors, np.where(np.isnan(errors), np.nan, np.nan if bound is None else bound), other)
        rolled = [h for h in snapshots if h.get("return") is not None]
        self.returns.set([h["k"] for h in rolled], [h["return"] for h in rolled],
                         np.full(len(rolled), data["return_exact"]))
        self.readout.content = readout_table(data, snapshots[-1] if snapshots else None, final, run.config.gamma)


    def _compare(self, run, final: dict) -> None:
        """A row for each finished run of this tab: method, iterations, time per iteration, its distance to V*
        and its policy's sub-optimality, the greedy actions that changed in its last iteration (LSPI)."""
        cfg = run.config
        key = cfg.model_dump_json()
        last = run.history[-1] if run.history else {}
        per_iteration = 1000 * run.summary["timing"]["algorithm_s"] / max(1, len(run.history))
        self.tried[key] = (cfg.algorithm.name, f"{cfg.gamma:g}", f"{cfg.samples:,}", str(len(run.history)),
                           f"{per_iteration:.1f}", svg.number(final["error_v"], 4),
                           svg.number(final["suboptimality"], 4), str(last.get("policy_changes", "–")))
        while len(self.tried) > 12:
            self.tried.pop(next(iter(self.tried)))
        head = ("method", "γ", "samples", "iterations", "ms per iteration", "‖V̂ − V*‖∞", "‖Q* − Q^ĥ‖∞",
                "actions changed last")
        rows = "".join("<tr>" + "".join(f"<td>{html.escape(v)}</td>" for v in row) + "</tr>"
                       for row in self.tried.values())
        self.compared.content = ('<table id="runs-compared" style="font-size:11px"><tr>'
                                 + "".join(f"<th>{html.escape(h)}</th>" for h in head) + f"</tr>{rows}</table>")


def readout_table(data: dict, last: dict | None, final: dict | None, gamma: float) -> str:
    """The reference, ε and the bounds beside what is measured; a bound at least the widest gap two returns can
    have, (ρ_max − ρ_min)/(1 − γ), is called vacuous."""
    span = data["return_span"]

    def bound_text(value) -> str:
        if value is None:
            return "–"
        return f"{svg.number(value, 4)}" + (" (vacuous: ≥ any gap between returns, "
                                             f"{svg.number(span, 4)})" if value >= span else "")

    g0, g1 = data["grid"]
    rows = [("exact Q*", f"fuzzy Q-iteration on {g0} × {g1}, {data['sweeps']} sweeps to δ ≤ 1e-6 "
                         f"({data['seconds']:.1f} s, once; then from the cache)")]
    if last is not None:
        rows += [(f"‖V̂ − V*‖∞ (iteration {last['k']})", svg.number(last["error_v"], 4)),
                 ("greedy action ≠ exact", f"{100 * last['policy_differs']:.1f} % of states")]
    rows.append(("ε = ‖Q* − FPQ*‖∞" if data["epsilon"] is not None else "ε",
                 "–" if data["epsilon"] is None else svg.number(data["epsilon"], 4)))
    rows.append((f"bound 2ε/(1 − γ), γ = {gamma:g}", bound_text(data["bound_q"])))
    if final is not None:
        rows += [("sub-optimality ‖Q* − Q^ĥ‖∞ (measured)", svg.number(final["suboptimality"], 4)),
                 ("its bound " + ("4ε/(1 − γ)²" if final["bound_q"] is not None else "2γε/(1 − γ)²"),
                  bound_text(final["bound_suboptimality"]) if final["bound_suboptimality"] is not None
                  else final["epsilon_is"]),
                 ("return from the start: exact, approximate",
                  f"{svg.number(final['return_exact'], 6)}, "
                  f"{'–' if final['return'] is None else svg.number(final['return'], 6)}")]
    body = "".join(f"<tr><td>{html.escape(k)}</td><td>{html.escape(v)}</td></tr>"
                   for k, v in rows)
    return f'<table id="reference-readout" style="font-size:12px">{body}</table>'
