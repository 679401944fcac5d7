"""Small static charts as inline SVG for `gui.add_html`: lines, markers, shaded bands, and matrices as tables.

uPlot serves the live convergence plots; these are for pictures uPlot does not draw well:
a shaded region where a cost is infinite, markers on a curve, the unit circle.
"""

import html
from dataclasses import dataclass, field

import numpy as np

W, H = 300, 170
PAD_L, PAD_R, PAD_T, PAD_B = 42, 8, 18, 28


@dataclass
class Line:
    x: np.ndarray
    y: np.ndarray
    color: str = "#3b6fd4"
    label: str = ""
    dash: str = ""


@dataclass
class Marker:
    x: float
    y: float
    color: str
    label: str = ""


@dataclass
class Chart:
    xlim: tuple[float, float]
    ylim: tuple[float, float]
    title: str = ""
    xlabel: str = ""
    ylabel: str = ""
    lines: list[Line] = field(default_factory=list)
    markers: list[Marker] = field(default_factory=list)
    bands: list[tuple[float, float, str]] = field(default_factory=list)  # x0, x1, label
    vlines: list[tuple[float, str, str]] = field(default_factory=list)  # x, color, label
    hlines: list[tuple[float, str, str]] = field(default_factory=list)  # y, color, label
    id: str = ""

    def sx(self, x):
        x0, x1 = self.xlim
        return PAD_L + (np.asarray(x, float) - x0) / (x1 - x0) * (W - PAD_L - PAD_R)

    def sy(self, y):
        y0, y1 = self.ylim
        y = np.clip(np.asarray(y, float), y0 - (y1 - y0), y1 + (y1 - y0))  # keep inf and huge values drawable
        return PAD_T + (y1 - y) / (y1 - y0) * (H - PAD_T - PAD_B)

    def svg(self) -> str:
        e = html.escape
        out = [f'<svg id="{e(self.id)}" viewBox="0 0 {W} {H}" width="100%" style="font:10px sans-serif;background:#fff">',
               f'<defs><clipPath id="{e(self.id)}-clip"><rect x="{PAD_L}" y="{PAD_T}" width="{W - PAD_L - PAD_R}" '
               f'height="{H - PAD_T - PAD_B}"/></clipPath></defs>',
               f'<text x="{W / 2}" y="11" text-anchor="middle" font-weight="bold">{e(self.title)}</text>']
        top, bottom = PAD_T, H - PAD_B
        for x0, x1, label in self.bands:
            a, b = sorted((float(self.sx(max(x0, self.xlim[0]))), float(self.sx(min(x1, self.xlim[1])))))
            if b > a:
                out.append(f'<rect class="band" x="{a:.1f}" y="{top}" width="{b - a:.1f}" height="{bottom - top}" '
                           f'fill="#e74c3c" fill-opacity="0.15"><title>{e(label)}</title></rect>')
        out += self._axes()
        g = [f'<g clip-path="url(#{e(self.id)}-clip)">']
        for x, color, label in self.vlines:
            px = float(self.sx(x))
            g.append(f'<line x1="{px:.1f}" y1="{top}" x2="{px:.1f}" y2="{bottom}" stroke="{color}" stroke-dasharray="3 2">'
                     f'<title>{e(label)}</title></line>')
        for y, color, label in self.hlines:
            py = float(self.sy(y))
            g.append(f'<line x1="{PAD_L}" y1="{py:.1f}" x2="{W - PAD_R}" y2="{py:.1f}" stroke="{color}" '
                     f'stroke-dasharray="3 2"><title>{e(label)}</title></line>')
        for line in self.lines:
            ok = np.isfinite(line.y)
            for seg in np.split(np.arange(len(ok)), np.flatnonzero(np.diff(ok.astype(int))) + 1):
                seg = seg[ok[seg]]
                if len(seg) > 1:
                    pts = " ".join(f"{a:.1f},{b:.1f}" for a, b in zip(self.sx(line.x[seg]), self.sy(line.y[seg])))
                    dash = f' stroke-dasharray="{line.dash}"' if line.dash else ""
                    g.append(f'<polyline points="{pts}" fill="none" stroke="{line.color}" stroke-width="1.6"{dash}/>')
        for mk in self.markers:
            if np.isfinite(mk.y):
                g.append(f'<circle class="marker" cx="{float(self.sx(mk.x)):.1f}" cy="{float(self.sy(mk.y)):.1f}" r="4" '
                         f'fill="{mk.color}"><title>{e(mk.label)}</title></circle>')
        out += g + ["</g>"]
        out += self._legend()
        return "".join(out) + "</svg>"

    def _axes(self) -> list[str]:
        top, bottom, left, right = PAD_T, H - PAD_B, PAD_L, W - PAD_R
        out = [f'<rect x="{left}" y="{top}" width="{right - left}" height="{bottom - top}" fill="none" stroke="#999"/>']
        for v in np.linspace(*self.xlim, 5):
            out.append(f'<text x="{float(self.sx(v)):.1f}" y="{bottom + 11}" text-anchor="middle">{v:.3g}</text>')
        for v in np.linspace(*self.ylim, 5):
            out.append(f'<text x="{left - 3}" y="{float(self.sy(v)) + 3:.1f}" text-anchor="end">{v:.3g}</text>')
        out.append(f'<text x="{(left + right) / 2}" y="{H - 3}" text-anchor="middle">{html.escape(self.xlabel)}</text>')
        out.append(f'<text x="9" y="{(top + bottom) / 2}" text-anchor="middle" transform="rotate(-90 9 {(top + bottom) / 2})">'
                   f'{html.escape(self.ylabel)}</text>')
        return out

    def _legend(self) -> list[str]:
        items = [(ln.color, ln.label) for ln in self.lines if ln.label] + [(m.color, m.label) for m in self.markers if m.label]
        out, x = [], PAD_L + 4
        for color, label in items:
            out.append(f'<rect x="{x}" y="{PAD_T + 4}" width="8" height="8" fill="{color}"/>'
                       f'<text x="{x + 10}" y="{PAD_T + 11}">{html.escape(label)}</text>')
            x += 16 + 5.5 * len(label)
        return out


def eigenvalue_plot(z: np.ndarray, id: str, title: str = "eigenvalues of A − BK") -> str:
    """Closed-loop eigenvalues in the complex plane against the unit circle (discrete-time stability)."""
    r = max(1.2, float(np.abs(z).max()) * 1.1 if len(z) else 1.2)
    size = 170
    s = lambda v: size / 2 + v / r * (size / 2 - 10)  # noqa: E731
    out = [f'<svg id="{id}" viewBox="0 0 {size} {size + 14}" width="60%" style="font:10px sans-serif;background:#fff">',
           f'<text x="{size / 2}" y="11" text-anchor="middle" font-weight="bold">{html.escape(title)}</text>',
           f'<g transform="translate(0,14)"><line x1="0" y1="{size / 2}" x2="{size}" y2="{size / 2}" stroke="#ccc"/>',
           f'<line x1="{size / 2}" y1="0" x2="{size / 2}" y2="{size}" stroke="#ccc"/>',
           f'<circle cx="{size / 2}" cy="{size / 2}" r="{s(1) - size / 2:.1f}" fill="none" stroke="#555"/>']
    for v in z:
        color = "#27ae60" if abs(v) < 1 else "#c0392b"
        out.append(f'<circle class="eig" cx="{s(v.real):.1f}" cy="{s(-v.imag):.1f}" r="3.5" fill="{color}">'
                   f'<title>{v.real:.4f} {v.imag:+.4f}j, |λ| = {abs(v):.4f}</title></circle>')
    return "".join(out) + "</g></svg>"


def matrix_table(M: np.ndarray, id: str, title: str, rows=None, cols=None, digits: int = 4) -> str:
    M = np.atleast_2d(M)
    rows = rows or [""] * M.shape[0]
    head = "".join(f"<th>{html.escape(c)}</th>" for c in cols) if cols else ""
    body = "".join(f"<tr><th>{html.escape(rn)}</th>" + "".join(f"<td>{v:.{digits}g}</td>" for v in row) + "</tr>"
                   for rn, row in zip(rows, M))
    return (f'<div style="font-size:11px;margin:4px 0"><b>{title}</b><table id="{id}" class="matrix" '
            f'style="border-collapse:collapse;text-align:right" cellpadding="2">'
            f'{"<tr><th></th>" + head + "</tr>" if head else ""}{body}</table></div>')
