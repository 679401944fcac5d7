"""HTML pieces of the lesson panels: colour legends, action swatches, rollout readouts, states as text."""

import html

import numpy as np

from lab.charts import svg
from lab.common.colors import action_colors, to_uint8, viridis


def legend_html(lo: float, hi: float, actions: np.ndarray | None, label: str) -> str:
    stops = ", ".join(f"rgb{tuple(int(c) for c in to_uint8(viridis(t, 0, 1)))}" for t in np.linspace(0, 1, 9))
    out = (f'<div style="font-size:12px"><span class="legend-label">{html.escape(label)}</span><div style="display:flex;align-items:center;gap:6px">'
           f'<span>{lo:.4g}</span><div style="flex:1;height:10px;background:linear-gradient(to right,{stops})"></div>'
           f'<span>{hi:.4g}</span></div>')
    if actions is not None:
        out += action_swatches(actions)
    return out + "</div>"


def action_swatches(actions: np.ndarray) -> str:
    swatches = "".join(
        f'<span style="display:inline-block;margin-right:8px"><span style="display:inline-block;width:10px;'
        f'height:10px;background:rgb{tuple(int(c) for c in to_uint8(col))}"></span> u = {a:g}</span>'
        for a, col in zip(actions.ravel(), action_colors(actions)))
    return f'<div style="margin-top:4px">greedy policy: {swatches}</div>'


def rollout_rows(run, ret, success, ttg, where: str, gamma_changed: bool) -> list[tuple[str, str, str]]:
    """The greedy rollout's readouts, saying where it starts and that returns under different γ do not compare.
    A task that is to stay in the goal region for the whole rollout (hold_s ≥ duration_s: balancing) has no time
    to goal: its success says whether it held."""
    e = run.config.evaluation
    hold_task = e.hold_s >= e.duration_s
    return [
        ("rollout from", "readout-start", html.escape(where)),
        (f"return (γ = {run.config.gamma:g})", "readout-return", "–" if ret is None else svg.number(ret, 6)),
        ("held for the whole rollout" if hold_task else "success", "readout-success",
         "–" if success is None else ("yes" if success else "no")),
        *([] if hold_task else [("time to goal", "readout-ttg", "–" if ttg is None else f"{ttg:.2f} s")]),
    ] + ([("", "readout-gamma-note", "γ changed: a return is discounted by its own γ, so returns under different "
           "γ are not comparable; compare success and time to goal")] if gamma_changed else [])


def state_text(names, x) -> str:
    return ", ".join(f"{n} = {svg.number(float(v), 3)}" for n, v in zip(names, x))
