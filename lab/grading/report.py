"""What grading writes for people: a student's feedback.md and the teacher's report.html (one static file: the
class's distribution per task, then each student's feedback with the convergence plot and the rollout)."""

import html
import re
from collections import Counter
from pathlib import Path

import numpy as np

from lab.grading.evidence import Evidence
from lab.spec.config import make_config

MAX_WHY = 600  # characters of one reason shown


def one_line(text: str) -> str:
    """A student's text as one line of at most MAX_WHY characters (whitespace folded, the rest cut with '…'): what
    feedback shows of it."""
    line = " ".join(str(text).split())
    return line if len(line) <= MAX_WHY else line[:MAX_WHY - 1] + "…"


def fenced(text: str, indent: str = "") -> list[str]:
    """`text` as a fenced block that no text can close or break out of: one line, at most MAX_WHY characters,
    behind a fence longer than any run of backticks in it. A reason may quote what a student's code said."""
    line = one_line(text)
    fence = "`" * max(3, 1 + max((len(run) for run in re.findall(r"`+", line)), default=0))
    return [f"{indent}{fence}text", f"{indent}{line}", f"{indent}{fence}"]


def feedback(assignment, student: str, results) -> str:
    """A student's feedback.md: the lab's words as Markdown, every reason (which may quote the student's code)
    as fenced text under its item."""
    total = sum(r.points for r in results)
    lines = [f"# {assignment.title}: {student}", "", f"**{total:g} of {assignment.points:g} points**", ""]
    for task, r in zip(assignment.tasks, results):
        lines += [f"## {task.title} — {r.points:g} / {r.max_points:g}", ""]
        for item in r.items:
            mark = "✓" if not item["why"] else "✗"
            lines.append(f"- {mark} {item['asks']} ({item['points']:g} / {item['max_points']:g})")
            if item["why"]:
                lines += ["", *fenced(item["why"], indent="  "), ""]
        lines.append("")
    return "\n".join(lines)


def _histogram(task, results) -> str:
    """Students per score of one task, as bars (one per score from 0 to the task's points)."""
    counts = Counter(r.points for r in results if r.task == task.id)
    scores = sorted(set(counts) | {0.0, float(task.points)})
    top = max(counts.values(), default=1)
    w, h, pad, bar = 320, 150, 28, 240 / max(len(scores), 1)
    parts = [f"<svg id='hist-{html.escape(task.id)}' class='hist' viewBox='0 0 {w} {h + 40}' "
             f"xmlns='http://www.w3.org/2000/svg' font-family='sans-serif' font-size='11'>",
             f"<text x='{w / 2}' y='12' text-anchor='middle' font-weight='bold'>{html.escape(task.id)}: students "
             f"per score (of {task.points:g})</text>"]
    for i, score in enumerate(scores):
        n = counts.get(score, 0)
        x, height = pad + i * bar, (h - 30) * n / top
        parts.append(f"<rect class='bar' x='{x + 2:.1f}' y='{h - height:.1f}' width='{bar - 4:.1f}' "
                     f"height='{height:.1f}' fill='#3b6fd4'><title>{n} students: {score:g} points</title></rect>")
        parts.append(f"<text x='{x + bar / 2:.1f}' y='{h - height - 3:.1f}' text-anchor='middle'>{n}</text>")
        parts.append(f"<text x='{x + bar / 2:.1f}' y='{h + 14}' text-anchor='middle'>{score:g}</text>")
    parts.append(f"<text x='{w / 2}' y='{h + 32}' text-anchor='middle'>points</text></svg>")
    return "".join(parts)


def _run_pictures(r, out: Path) -> str:
    from lab.charts.svg import Chart, Line

    if r.folder is None:
        return ""
    folder = out / r.folder
    try:
        import json

        config = make_config(json.loads((folder / "summary.json").read_text())["config"])
        ev = Evidence(config, folder)
        delta = ev.series("convergence/delta")
        rollout = ev.rollout
    except (OSError, ValueError, KeyError):
        return "<p>(the run's files could not be read)</p>"
    parts = []
    if len(delta):
        parts.append(Chart(title="convergence", xlabel="iteration", ylabel="‖Δ‖", log_y=True, x_integer=True,
                           lines=[Line(np.arange(1, len(delta) + 1), delta)], id=f"delta-{r.student}-{r.task}").svg())
    if rollout is not None:
        t, x, _ = rollout
        colors = ["#3b6fd4", "#d4553b", "#2e9e5b", "#9b59b6", "#e0a100", "#555555"]
        lines = [Line(t, x[:, i], color=colors[i % len(colors)], label=name)
                 for i, name in enumerate(ev.system.state_names[:6])]
        parts.append(Chart(title="greedy rollout", xlabel="t (s)", ylabel="state", lines=lines,
                           id=f"rollout-{r.student}-{r.task}").svg())
    return "<div class='pics'>" + "".join(parts) + "</div>"


SECTION = "report-section.html"  # a student's part of report.html, written as soon as they are graded


def student_section(student: str, results, out: Path) -> str:
    """One student's part of report.html: each task's rubric items, its convergence plot and its rollout."""
    body = []
    for r in results:
        items = "".join(f"<li class='{'ok' if not i['why'] else 'no'}'>{html.escape(i['asks'])} "
                        f"({i['points']:g}/{i['max_points']:g}){' — ' + html.escape(one_line(i['why'])) if i['why'] else ''}"
                        f"</li>" for i in r.items)
        body.append(f"<h3>{html.escape(r.task)}: {r.points:g} / {r.max_points:g}</h3><ul>{items}</ul>"
                    + _run_pictures(r, out))
    return f"<section id='{html.escape(student)}'><h2>{html.escape(student)}</h2>{''.join(body)}</section>"


def _same_code(copies: list[dict]) -> str:
    """The groups of students who handed in the same code (lab/grading/copies.py), for the teacher to look at."""
    if not copies:
        return ""
    rows = "".join(f"<li><b>{html.escape(c['task'])}</b> ({html.escape(c['file'])}): "
                   + ", ".join(f"<a href='#{html.escape(s)}'>{html.escape(s)}</a>" for s in c["students"]) + "</li>"
                   for c in copies)
    return (f"<section id='same-code'><h2>The same code handed in more than once</h2><p>These files are the same "
            f"once names, comments, docstrings and layout are set aside. The grades above do not change for it: "
            f"look at them.</p><ul>{rows}</ul></section>")


def report(assignment, results, out: Path, copies: tuple[dict, ...] | list[dict] = ()) -> str:
    """The teacher's page: the class's distribution per task, the table of grades, the groups of students who
    handed in the same code, then each student's section (the one saved beside their feedback when they were
    graded, else rendered now)."""
    by_student: dict[str, list] = {}
    for r in results:
        by_student.setdefault(r.student, []).append(r)
    totals = [sum(r.points for r in rs) for rs in by_student.values()]
    head = (f"<h1>{html.escape(assignment.title)}</h1><p>{len(by_student)} submissions; mean "
            f"{np.mean(totals) if totals else 0:.2f} of {assignment.points:g} points</p>")
    hist = "".join(_histogram(t, results) for t in assignment.tasks)
    rows = []
    for student, rs in by_student.items():
        cells = "".join(f"<td class='{'full' if r.points == r.max_points else 'part'}'>{r.points:g}/{r.max_points:g}"
                        f"</td>" for r in rs)
        rows.append(f"<tr><td><a href='#{html.escape(student)}'>{html.escape(student)}</a></td>{cells}"
                    f"<td>{sum(r.points for r in rs):g}</td></tr>")
    table = ("<table id='grades'><tr><th>student</th>" + "".join(f"<th>{html.escape(t.id)}</th>"
             for t in assignment.tasks) + "<th>total</th></tr>" + "".join(rows) + "</table>")
    sections = []
    for student, rs in by_student.items():
        saved = out / student / SECTION
        sections.append(saved.read_text() if saved.is_file() else student_section(student, rs, out))
    style = ("body{font-family:sans-serif;max-width:1100px;margin:2em auto;color:#222} table{border-collapse:"
             "collapse} td,th{border:1px solid #ccc;padding:2px 8px} .full{background:#e3f5e8} .part{background:"
             "#fbe9e6} li.ok{color:#2e7d32} li.no{color:#b23b2a} .pics,.hists{display:flex;flex-wrap:wrap;gap:1em}"
             " .pics svg,.hists svg{width:480px;height:auto}")
    return (f"<!doctype html><html><head><meta charset='utf-8'><title>{html.escape(assignment.title)}</title>"
            f"<style>{style}</style></head><body>{head}<div class='hists'>{hist}</div>{table}{_same_code(list(copies))}{''.join(sections)}"
            "</body></html>")
