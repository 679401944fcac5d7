"""The course material's numbers on the page: the Lesson tab's *source* panel (what the source publishes, where,
with which settings) and the Lab tab's compact *source vs this run* table (summary.json's `source` block).

Pure HTML from the lesson's entries and the run's summary (lab/spec/sources.py): the session puts it in the page.
"""

import html

import numpy as np

from lab.charts.svg import number
from lab.spec.sources import SourceEntry, setting_changes

INLINE_ENTRIES = 8  # a vector up to this long is written out in the compact table; longer: its shape


def _is_table(value) -> bool:
    return isinstance(value, list) and any(isinstance(v, list) for v in value)


def _scalar(v, digits: int = 6) -> str:
    if v is None:
        return "—"
    if isinstance(v, str):
        return html.escape(v)
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, int) or (isinstance(v, float) and v.is_integer() and abs(v) < 1e15):
        return f"{int(v):,}".replace(",", " ") if abs(v) >= 1e4 else str(int(v))
    return number(float(v), digits)


def compact(value) -> str:
    """A value in one cell: a number, a short vector written out, else its shape."""
    if not isinstance(value, list):
        return _scalar(value)
    if not _is_table(value) and len(value) <= INLINE_ENTRIES:
        return "[" + ", ".join(_scalar(v, 6) for v in value) + "]"
    shape = np.shape(np.array(value, dtype=object)) if _is_table(value) else (len(value),)
    return {1: "vector of {}", 2: "{} × {} matrix"}.get(len(shape), " × ".join(["{}"] * len(shape)) + " table") \
        .format(*shape)


def full(value) -> str:
    """A value in full: a number, a vector as a row, a matrix as a table, a table of pairs as rows of 'a; b'."""
    if not isinstance(value, list):
        return _scalar(value)
    if not _is_table(value):
        return "[" + ", ".join(_scalar(v, 6) for v in value) + "]"
    rows = []
    for i, row in enumerate(value):
        cells = "".join(f"<td>{'; '.join(_scalar(x, 4) for x in c) if isinstance(c, list) else _scalar(c, 6)}</td>"
                        for c in (row if isinstance(row, list) else [row]))
        rows.append(f"<tr><th>{i}</th>{cells}</tr>")
    return ('<table class="source-values" style="border-collapse:collapse;text-align:right" cellpadding="2">'
            + "".join(rows) + "</table>")


def _with_unit(text: str, unit: str) -> str:
    return f"{text} {html.escape(unit)}" if unit and text not in ("—",) else text


def lesson_panel(entries: list[SourceEntry], config: dict) -> str:
    """The Lesson tab's panel: each published quantity in full, where it is published, the source's settings."""
    if not entries:
        return ""
    items = []
    for e in entries:
        settings = ", ".join(f"{html.escape(k)} = {html.escape(str(v))}" for k, v in e.setting.items())
        changed = setting_changes(e, config)
        items.append(
            '<div class="source-entry" style="margin:6px 0;border-top:1px solid #ddd;padding-top:4px">'
            f"<b>{html.escape(e.quantity)}</b>"
            f'<div class="source-published">published: {_with_unit(full(e.published), e.unit)}</div>'
            f'<div style="color:#555">{html.escape(e.cite)}</div>'
            + (f'<div style="color:#555">the source\'s setting: {settings}</div>' if settings else "")
            + (f'<div style="color:#555">{html.escape(e.note)}</div>' if e.note else "")
            + (f'<div class="source-changed" style="color:#a04000">⚠ the lesson now differs: '
               f'{html.escape("; ".join(changed))}</div>' if changed else "")
            + "</div>")
    return ('<div id="source-panel" style="font-size:12px"><b style="font-size:13px">What the source publishes</b>'
            + "".join(items) + "</div>")


def _difference(row: dict) -> str:
    d = row.get("difference")
    only = row.get("one_sided") or []
    missing = (f"; entries {', '.join(str(i + 1) for i in only)}: a value on one side only" if only else "")
    if d is None:
        return "—" + missing
    verdict = "" if row.get("agrees") is None else " ✓" if row["agrees"] else " ✗"
    tol = "" if row.get("tolerance") is None else f" (tolerance {number(row['tolerance'], 2)})"
    prefix = "max |Δ| = " if isinstance(row.get("lab"), list) else "Δ = "
    return f"{prefix}{number(d, 3)}{verdict}{tol}{missing}"


def run_table(entries: list[SourceEntry], rows: list[dict] | None) -> str:
    """The Lab tab's table: published, this run's value and the difference; before the run ends, the published
    values alone. rows: the run's summary.json `source` block (None while it runs)."""
    if not entries:
        return ""
    body = []
    for i, e in enumerate(entries):
        row = rows[i] if rows is not None and i < len(rows) else None
        lab = "when the run ends" if row is None else _with_unit(compact(row["lab"]), e.unit)
        body.append(f'<tr class="source-row"><td>{html.escape(e.quantity)}</td>'
                    f'<td class="source-published">{_with_unit(compact(e.published), e.unit)}</td>'
                    f'<td class="source-lab">{lab}</td>'
                    f'<td class="source-difference">{"" if row is None else _difference(row)}</td></tr>')
        if row is not None and isinstance(row["lab"], list) and compact(row["lab"]) != full(row["lab"]):
            body.append('<tr class="source-full"><td colspan="4"><details><summary>both in full</summary>'
                        f'<div>published</div>{full(e.published)}<div>this run</div>{full(row["lab"])}'
                        "</details></td></tr>")
        notes = []
        if row is not None and row.get("setting_differs"):
            notes.append("⚠ not the source's setting: " + "; ".join(row["setting_differs"]))
        if e.note:
            notes.append(e.note)
        if notes:
            body.append('<tr class="source-note"><td colspan="4" style="color:#555;padding-bottom:4px">'
                        + html.escape(" ".join(notes)) + "</td></tr>")
    return ('<div style="font-size:12px;margin-top:6px"><b>The source vs this run</b>'
            '<table id="source-table" style="border-collapse:collapse;font-size:12px" cellpadding="2">'
            "<tr><th>quantity</th><th>published</th><th>this run</th><th>difference</th></tr>"
            + "".join(body) + "</table></div>")
