"""The lab's charts: inline SVG for `gui.add_html`, drawn by the server, readable by a person and by a test.

Every chart the page shows is one of these (viser 1.1.1's uPlot draws nothing for a plot created
empty and filled later, and labels its ticks without minus signs). A chart draws what it holds
from the first frame: lines, a dot for a lone point, markers, shaded bands; its axes fit the data,
ticks fall on 1-2-5 steps and keep their signs (−2.0k, 2e-4, −4e24: a few characters whatever the data), and
a log axis labels its decades (1e-8 … 100). On a linear axis, the few values OFF_SCALE-fold larger in magnitude
than the rest (a diverged iterate's return, −4e24 beside −56) do not set the range: each is a triangle on the
edge it lies beyond, and the chart says how many and how far. Tick texts carry the classes
`xtick` and `ytick`, series the class `series`, off-scale marks `off-scale`.
"""

import html
from dataclasses import dataclass, field

import numpy as np

W, H = 300, 170
PAD_L, PAD_R, PAD_T, PAD_B = 44, 8, 18, 30
MINUS = "\u2212"
LINE_H = 11  # a line of title or legend text
TITLE_CHARS = 58  # a title line's characters (bold 10 px in the 300-unit width)
CHAR_W = 5.5  # a 10-px sans-serif character, on average
OFF_SCALE = 1e4  # a gap this wide between the values' magnitudes puts the larger side (at most half) off the scale


def nice_step(span: float, count: int = 5) -> float:
    """A 1, 2 or 5 × 10ⁿ step giving about `count` ticks over `span`."""
    raw = span / max(count, 1)
    exponent = np.floor(np.log10(raw))
    for m in (1.0, 2.0, 5.0, 10.0):
        if m * 10 ** exponent >= raw * 0.999:
            return float(m * 10 ** exponent)
    return float(10 ** (exponent + 1))


def linear_ticks(lo: float, hi: float, count: int = 5, integer: bool = False) -> np.ndarray:
    """About `count` ticks at a round step (1, 2 or 5 × 10^k) within [lo, hi]; whole numbers only if `integer`."""
    step = nice_step(hi - lo, count)
    if integer:
        step = max(step, 1.0)
    first = np.ceil(lo / step - 1e-9) * step
    ticks = np.arange(first, hi + step * 1e-6, step)
    return np.where(np.abs(ticks) < step * 1e-9, 0.0, ticks)


def format_ticks(ticks: np.ndarray) -> list[str]:
    """Labels for evenly spaced ticks: signs kept (−), thousands as k and M, values from 10⁹ and below 10⁻³ as
    −4e24 and 2e-4."""
    ticks = np.asarray(ticks, float)
    if len(ticks) == 0:
        return []
    step = float(np.min(np.diff(ticks))) if len(ticks) > 1 else max(abs(float(ticks[0])), 1.0)
    scale = float(np.abs(ticks).max())
    if scale >= 1e9:
        exponent = int(np.floor(np.log10(scale)))
        unit, suffix = 10.0 ** exponent, f"e{exponent}"
    elif scale >= 1e6:
        unit, suffix = 1e6, "M"
    elif scale >= 1e3:
        unit, suffix = 1e3, "k"
    elif 0 < scale < 1e-3:
        exponent = int(np.floor(np.log10(scale)))
        unit, suffix = 10.0 ** exponent, f"e{exponent}"
    else:
        unit, suffix = 1.0, ""
    decimals = max(0, int(-np.floor(np.log10(step / unit) + 1e-9)))
    out = []
    for v in ticks:
        if v == 0:
            out.append("0")
            continue
        text = f"{v / unit:.{decimals}f}{suffix}"
        out.append(text.replace("-", MINUS, 1) if text.startswith("-") else text)
    return out


def format_decade(exponent: int) -> str:
    """10ⁿ as a tick label: 0.01 … 1000 written out, 1e-8 and 1e6 beyond."""
    if -2 <= exponent <= 3:
        return f"{10.0 ** exponent:.{max(0, -exponent)}f}"
    return f"1e{exponent}"


def log_ticks(lo: float, hi: float, count: int = 7) -> list[int]:
    """The decades labelled on a log axis over [lo, hi] (every 1, 2, 3, … decades so that at most `count` show)."""
    first, last = int(np.ceil(np.log10(lo) - 1e-9)), int(np.floor(np.log10(hi) + 1e-9))
    every = max(1, int(np.ceil((last - first + 1) / count)))
    return [e for e in range(first, last + 1) if e % every == 0]


def number(v: float, digits: int = 4) -> str:
    """A value for reading: `digits` significant digits, a minus sign, no 1e-16 noise (see `matrix_table`)."""
    if not np.isfinite(v):
        return "∞" if v > 0 else f"{MINUS}∞" if v < 0 else "–"
    text = f"{v:.{digits}g}"
    if "e" in text:
        mantissa, exponent = text.split("e")
        text = f"{mantissa}e{int(exponent)}"
    return text.replace("-", MINUS, 1) if text.startswith("-") else text


@dataclass
class Line:
    x: np.ndarray
    y: np.ndarray
    color: str = "#3b6fd4"
    label: str = ""
    dash: str = ""
    width: float = 1.6


@dataclass
class Marker:
    x: float
    y: float
    color: str
    label: str = ""  # in the legend (and on hover)
    hover: str = ""  # on hover only (many points: no legend entry each)


@dataclass
class Chart:
    """One chart. xlim/ylim None: fitted to the data (lines and markers). log_y: a log axis (values ≤ 0 not drawn)."""

    xlim: tuple[float, float] | None = None
    ylim: tuple[float, float] | None = None
    title: str = ""
    xlabel: str = ""
    ylabel: str = ""
    lines: list[Line] = field(default_factory=list)
    markers: list[Marker] = field(default_factory=list)
    bands: list[tuple[float, float, str]] = field(default_factory=list)  # x0, x1, label
    vlines: list[tuple[float, str, str]] = field(default_factory=list)  # x, color, label
    hlines: list[tuple[float, str, str]] = field(default_factory=list)  # y, color, label
    id: str = ""
    log_y: bool = False
    x_integer: bool = False
    empty_text: str = "no data yet"
    width: int = W  # the plot's size in SVG units (a wide chart on a wide panel keeps its text the same size)
    height: int = H

    def __post_init__(self):
        xs = [np.asarray(ln.x, float) for ln in self.lines] + [np.array([m.x for m in self.markers], float)]
        ys = [np.asarray(ln.y, float) for ln in self.lines] + [np.array([m.y for m in self.markers], float)]
        x, y = np.concatenate(xs), np.concatenate(ys)
        ok = np.isfinite(x) & np.isfinite(y) & ((y > 0) if self.log_y else True)
        self.has_data = bool(ok.any())
        self.in_scale = (-np.inf, np.inf)
        if self.ylim is None and not self.log_y and ok.sum() >= 3:
            self.in_scale = on_scale(y[ok])
        shown = ok & (y >= self.in_scale[0]) & (y <= self.in_scale[1])
        if self.xlim is None:
            self.xlim = _padded(x[ok], integer=self.x_integer)
        if self.ylim is None:
            if self.log_y:
                pos = y[ok]
                lo, hi = (float(pos.min()), float(pos.max())) if len(pos) else (1e-3, 1.0)
                self.ylim = (10.0 ** np.floor(np.log10(lo)), 10.0 ** np.ceil(np.log10(hi) + (hi == lo)))
            else:
                self.ylim = _padded(y[shown], nice=True)
        self.off_scale = y[ok & ~shown]
        if self.log_y:
            self._ly = (np.log10(self.ylim[0]), np.log10(self.ylim[1]))

    def sx(self, x):
        """x in data units to the SVG's x (the plot area between the left and right pads)."""
        x0, x1 = self.xlim
        return PAD_L + (np.asarray(x, float) - x0) / (x1 - x0) * (self.width - PAD_L - PAD_R)

    def sy(self, y):
        """y in data units to the SVG's y (down from the top; a log axis in decades)."""
        y = np.asarray(y, float)
        if self.log_y:
            y0, y1 = self._ly
            with np.errstate(divide="ignore", invalid="ignore"):
                y = np.log10(np.where(y > 0, y, np.nan))
        else:
            y0, y1 = self.ylim
        y = np.clip(y, y0 - (y1 - y0), y1 + (y1 - y0))  # keep inf and huge values drawable
        return PAD_T + (y1 - y) / (y1 - y0) * (self.height - PAD_T - PAD_B)

    def svg(self) -> str:
        """The chart: its title (wrapped onto as many lines as it needs) above the plot, the legend under it, off
        the data; the SVG grows to hold both."""
        e = html.escape
        titles = wrapped(self.title, TITLE_CHARS * self.width // W)
        legend, legend_rows = self._legend()
        above = LINE_H * (len(titles) - 1)
        w, h = self.width, self.height
        height = above + h + (LINE_H * legend_rows + 4 if legend_rows else 0)
        out = [f'<svg id="{e(self.id)}" class="lab-chart" viewBox="0 0 {w} {height}" width="100%" '
               f'style="font:10px sans-serif;background:#fff">',
               f'<defs><clipPath id="{e(self.id)}-clip"><rect x="{PAD_L}" y="{PAD_T - 2}" width="{w - PAD_L - PAD_R}" '
               f'height="{h - PAD_T - PAD_B + 4}"/></clipPath></defs>']  # a line on the top or bottom edge shows whole
        out += [f'<text class="title" x="{w / 2}" y="{11 + LINE_H * i}" text-anchor="middle" font-weight="bold">'
                f'{e(line)}</text>' for i, line in enumerate(titles)]
        out.append(f'<g transform="translate(0,{above})">')
        top, bottom = PAD_T, h - PAD_B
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
            g.append(f'<line x1="{PAD_L}" y1="{py:.1f}" x2="{w - PAD_R}" y2="{py:.1f}" stroke="{color}" '
                     f'stroke-dasharray="3 2"><title>{e(label)}</title></line>')
        for line in self.lines:
            g += self._series(line)
        for mk in self.markers:
            if not self.in_scale[0] <= mk.y <= self.in_scale[1]:
                g.append(self._off_scale_mark(mk.x, mk.y, mk.color, mk.hover or mk.label))
            elif np.isfinite(mk.y) and (mk.y > 0 or not self.log_y):
                g.append(f'<circle class="marker" cx="{float(self.sx(mk.x)):.1f}" cy="{float(self.sy(mk.y)):.1f}" r="4" '
                         f'fill="{mk.color}"><title>{e(mk.hover or mk.label)}</title></circle>')
        out += g + ["</g>"]
        if len(self.off_scale):
            out.append(self._off_scale_note())
        if not self.has_data:
            out.append(f'<text class="empty" x="{(PAD_L + w - PAD_R) / 2}" y="{(top + bottom) / 2}" text-anchor="middle" '
                       f'fill="#888">{e(self.empty_text)}</text>')
        out += legend
        return "".join(out) + "</g></svg>"

    def _series(self, line: Line) -> list[str]:
        x, y = np.asarray(line.x, float), np.asarray(line.y, float)
        ok = np.isfinite(x) & np.isfinite(y) & ((y > 0) if self.log_y else True)
        off = ok & ((y < self.in_scale[0]) | (y > self.in_scale[1]))
        ok &= ~off
        px, py = self.sx(x), self.sy(y)
        label = html.escape(line.label)
        out = [f'<g class="series" data-label="{label}">']
        out += [self._off_scale_mark(a, b, line.color) for a, b in zip(x[off], y[off])]
        dash = f' stroke-dasharray="{line.dash}"' if line.dash else ""
        for seg in np.split(np.arange(len(ok)), np.flatnonzero(np.diff(ok.astype(int))) + 1):
            seg = seg[ok[seg]]
            if len(seg) > 1:
                pts = " ".join(f"{a:.1f},{b:.1f}" for a, b in zip(px[seg], py[seg]))
                out.append(f'<polyline points="{pts}" fill="none" stroke="{line.color}" stroke-width="{line.width}"'
                           f' stroke-linejoin="round"{dash}/>')
            if len(seg) == 1 or (0 < ok.sum() <= 12 and not line.dash):  # a lone point, a short series' points: dots
                out += [f'<circle cx="{a:.1f}" cy="{b:.1f}" r="{max(2.0, line.width + 0.6):.1f}" fill="{line.color}"/>'
                        for a, b in zip(px[seg], py[seg])]
        return out + ["</g>"]

    def _off_scale_mark(self, x: float, y: float, color: str, hover: str = "") -> str:
        """A value beyond the scale: a triangle on the edge it lies beyond, pointing to it."""
        px = float(self.sx(x))
        if y < self.ylim[0]:
            tip, base = self.height - PAD_B - 1, self.height - PAD_B - 8
        else:
            tip, base = PAD_T + 1, PAD_T + 8
        text = html.escape(hover or f"{number(x)}: {number(y)}, off the scale")
        return (f'<polygon class="off-scale" points="{px - 4:.1f},{base} {px + 4:.1f},{base} {px:.1f},{tip}" '
                f'fill="{color}"><title>{text}</title></polygon>')

    def _off_scale_note(self) -> str:
        """How many values are off the scale, and how far they go, in words under the plot's top edge."""
        below, above = self.off_scale[self.off_scale < self.ylim[0]], self.off_scale[self.off_scale > self.ylim[1]]
        parts = [f"{len(v)} {'value' if len(v) == 1 else 'values'} off the scale, {word} {number(float(end), 2)}"
                 for v, word, end in ((below, "down to", below.min() if len(below) else 0),
                                      (above, "up to", above.max() if len(above) else 0)) if len(v)]
        return (f'<text class="off-scale-note" x="{self.width - PAD_R - 3}" y="{self.height - PAD_B - 11}" text-anchor="end" '
                f'fill="#555" paint-order="stroke" stroke="#fff" stroke-width="3">▼▲ {"; ".join(parts)}</text>'
                if len(below) and len(above) else
                f'<text class="off-scale-note" x="{self.width - PAD_R - 3}" y="{self.height - PAD_B - 11 if len(below) else PAD_T + 18}" '
                f'text-anchor="end" fill="#555" paint-order="stroke" stroke="#fff" stroke-width="3">'
                f'{"▼" if len(below) else "▲"} {parts[0]}</text>')

    def _axes(self) -> list[str]:
        top, bottom, left, right = PAD_T, self.height - PAD_B, PAD_L, self.width - PAD_R
        out = [f'<rect x="{left}" y="{top}" width="{right - left}" height="{bottom - top}" fill="none" stroke="#999"/>']
        xt = linear_ticks(*self.xlim, integer=self.x_integer)
        for v, text in zip(xt, format_ticks(xt)):
            px = float(self.sx(v))
            # a label centred on its tick, unless that would put it past the chart's right edge
            anchor = "end" if px + CHAR_W * len(text) / 2 > self.width else "middle"
            out.append(f'<line x1="{px:.1f}" y1="{top}" x2="{px:.1f}" y2="{bottom}" stroke="#eee"/>'
                       f'<text class="xtick" x="{px:.1f}" y="{bottom + 11}" text-anchor="{anchor}">{text}</text>')
        if self.log_y:
            decades = log_ticks(*self.ylim)
            for d in range(int(round(self._ly[0])), int(round(self._ly[1])) + 1):
                out.append(f'<line x1="{left}" y1="{float(self.sy(10.0 ** d)):.1f}" x2="{right}" '
                           f'y2="{float(self.sy(10.0 ** d)):.1f}" stroke="#eee"/>')
            yt = [(10.0 ** d, format_decade(d)) for d in decades]
        else:
            ticks = linear_ticks(*self.ylim)
            yt = list(zip(ticks, format_ticks(ticks)))
            out += [f'<line x1="{left}" y1="{float(self.sy(v)):.1f}" x2="{right}" y2="{float(self.sy(v)):.1f}" '
                    f'stroke="#eee"/>' for v, _ in yt]
        for v, text in yt:
            out.append(f'<text class="ytick" x="{left - 3}" y="{float(self.sy(v)) + 3:.1f}" text-anchor="end">{text}</text>')
        out.append(f'<text class="xlabel" x="{(left + right) / 2}" y="{self.height - 4}" text-anchor="middle">'
                   f'{html.escape(self.xlabel)}</text>')
        out.append(f'<text class="ylabel" x="9" y="{(top + bottom) / 2}" text-anchor="middle" '
                   f'transform="rotate(-90 9 {(top + bottom) / 2})">{html.escape(self.ylabel)}</text>')
        return out

    def _legend(self) -> tuple[list[str], int]:
        """The legend under the plot (its x label above it), in as many rows as it needs: (elements, rows)."""
        drawn = [ln for ln in self.lines if ln.label and np.isfinite(np.asarray(ln.y, float)).any()]  # (no data: none)
        items = list(dict.fromkeys([(ln.color, ln.label) for ln in drawn]  # a series in pieces: one entry
                                   + [(m.color, m.label) for m in self.markers if m.label]))
        if not items or (len(items) == 1 and not self.markers and drawn[0].label == self.ylabel):
            return [], 0  # one series named by its axis: no legend
        out: list[str] = []
        x, y = 4.0, self.height + 1.0
        for color, label in items:
            width = 16 + CHAR_W * len(label)
            if x + width > self.width - 4 and x > 4:  # wrap onto another row
                x, y = 4.0, y + LINE_H
            out.append(f'<rect class="legend-swatch" x="{x}" y="{y}" width="8" height="8" fill="{color}"/>'
                       f'<text class="legend" x="{x + 10}" y="{y + 7.5}">{html.escape(label)}</text>')
            x += width
        return out, int(round((y - self.height - 1.0) / LINE_H)) + 1


def wrapped(text: str, width: int) -> list[str]:
    """Text broken at spaces into lines of at most `width` characters (a longer word keeps its own line)."""
    lines: list[str] = []
    for word in text.split():
        if lines and len(lines[-1]) + 1 + len(word) <= width:
            lines[-1] += " " + word
        else:
            lines.append(word)
    return lines or [""]


def on_scale(y: np.ndarray) -> tuple[float, float]:
    """The values a linear axis is fitted to: |y| up to the widest gap between the sorted magnitudes, when that gap
    is OFF_SCALE-fold or more and leaves at least half of them below it (everything otherwise). A diverged
    iterate's −4e24 beside returns near −56 is off the scale; a learning curve that improves a thousandfold step
    by step, a count that starts at 1500 and falls to 0, or costs that are mostly one value, are not."""
    m = np.sort(np.abs(y))
    m = m[m > 0]
    if len(m) < 2:
        return (-np.inf, np.inf)
    gaps = m[1:] / m[:-1]
    lower = len(m) // 2
    if lower >= len(gaps):
        return (-np.inf, np.inf)
    i = lower + int(np.argmax(gaps[lower:]))
    if gaps[i] < OFF_SCALE:
        return (-np.inf, np.inf)
    return (-float(m[i]), float(m[i]))


def _padded(v: np.ndarray, integer: bool = False, nice: bool = False) -> tuple[float, float]:
    """An axis range over the values: a little room either side (a nice step outward for y); 0…1 with no data."""
    if len(v) == 0:
        return (0.0, 1.0)
    lo, hi = float(v.min()), float(v.max())
    if hi == lo:
        pad = max(abs(lo) * 0.1, 1.0 if integer else 1e-9 if lo == 0 else abs(lo) * 0.1) or 1.0
        lo, hi = lo - pad, hi + pad
    if integer:
        return (lo, hi) if hi - lo >= 1 else (lo, lo + 1)
    if nice:
        step = nice_step(hi - lo)
        lo2, hi2 = np.floor(lo / step + 1e-9) * step, np.ceil(hi / step - 1e-9) * step  # a value on a tick stays on it
        return (float(lo2), float(hi2))
    return (lo, hi)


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


def with_unit(name: str, unit: str) -> str:
    """An axis or series label: "F (N)"; a quantity without a unit keeps its bare name."""
    return f"{name} ({unit})" if unit and unit != "–" else name


def cleaned(M: np.ndarray, rel: float = 1e-9) -> np.ndarray:
    """Entries below rel × max|M| are rounding noise of a solver (1e-16): shown as 0."""
    M = np.asarray(M, float)
    scale = float(np.abs(M[np.isfinite(M)]).max()) if np.isfinite(M).any() else 0.0
    return np.where(np.abs(M) <= rel * scale, 0.0, M)


MAX_TABLE_COLUMNS = 6  # a wider matrix is drawn as a heat map, its numbers folded away


def matrix_table(M: np.ndarray, id: str, title: str, rows=None, cols=None, digits: int = 4) -> str:
    """A matrix for reading: `digits` significant digits, solver noise as 0; wider than MAX_TABLE_COLUMNS, a heat
    map (hover a cell for its value) with the table folded under it."""
    M = cleaned(np.atleast_2d(M))
    rows = rows or [""] * M.shape[0]
    head = "".join(f"<th>{html.escape(c)}</th>" for c in cols) if cols else ""
    body = "".join(f"<tr><th>{html.escape(rn)}</th>" + "".join(f"<td>{number(v, digits)}</td>" for v in row) + "</tr>"
                   for rn, row in zip(rows, M))
    table = (f'<table id="{id}" class="matrix" style="border-collapse:collapse;text-align:right" cellpadding="2">'
             f'{"<tr><th></th>" + head + "</tr>" if head else ""}{body}</table>')
    if M.shape[1] <= MAX_TABLE_COLUMNS:
        return f'<div style="font-size:11px;margin:4px 0"><b>{title}</b>{table}</div>'
    return (f'<div style="font-size:11px;margin:4px 0"><b>{title}</b>{heat_map(M, id + "-map", rows, cols or [""] * M.shape[1], digits)}'
            f'<details><summary>numbers</summary><div style="overflow-x:auto">{table}</div></details></div>')


def heat_map(M: np.ndarray, id: str, rows, cols, digits: int = 4) -> str:
    """Signed entries as colours: red positive, blue negative, white 0, on a symmetric scale ±max|M|."""
    n, m = M.shape
    longest = max([len(r) for r in rows] + [len(c) for c in cols] + [1])
    cell, left, top = 16, 8 + 5 * longest, 8 + 4 * longest  # room for the names (columns' slanted at 55°)
    scale = float(np.abs(M).max()) or 1.0
    out = [f'<svg id="{id}" class="heat-map" viewBox="0 0 {left + m * cell + 3 * longest} {top + n * cell + 16}" width="100%" '
           'style="font:8px sans-serif;background:#fff;max-width:360px">']
    for j, c in enumerate(cols):
        x = left + j * cell + cell / 2
        out.append(f'<text x="{x}" y="{top - 3}" text-anchor="start" transform="rotate(-55 {x} {top - 3})">{html.escape(c)}</text>')
    for i, r in enumerate(rows):
        out.append(f'<text x="{left - 2}" y="{top + i * cell + cell / 2 + 3}" text-anchor="end">{html.escape(r)}</text>')
        for j in range(m):
            t = M[i, j] / scale
            color = (255, int(255 * (1 - t)), int(255 * (1 - t))) if t >= 0 else (int(255 * (1 + t)), int(255 * (1 + t)), 255)
            out.append(f'<rect x="{left + j * cell}" y="{top + i * cell}" width="{cell - 1}" height="{cell - 1}" '
                       f'fill="rgb{color}"><title>{html.escape(r)}, {html.escape(cols[j])}: {number(M[i, j], digits)}'
                       '</title></rect>')
    out.append(f'<text x="{left}" y="{top + n * cell + 11}">blue {MINUS}{number(scale, 3)} · white 0 · red '
               f'+{number(scale, 3)}</text>')
    return "".join(out) + "</svg>"
