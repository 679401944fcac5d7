"""Lesson narratives: Markdown with $inline$ and $$display$$ LaTeX, rendered to HTML with MathML.

viser's markdown has no LaTeX; Chromium renders MathML natively, so formulas are converted
with latex2mathml and the page shows the result through `gui.add_html`.
"""

import html
import re

import markdown
from latex2mathml.converter import convert

MATH = re.compile(r"\$\$(.+?)\$\$|\$(.+?)\$", re.S)


def to_html(text: str) -> str:
    """Markdown → HTML; formulas become <math> elements (a formula that fails to convert stays as code)."""
    formulas: list[str] = []

    def stash(m: re.Match) -> str:
        display = m.group(1) is not None
        latex = (m.group(1) or m.group(2)).strip()
        try:
            mathml = convert(latex, display="block" if display else "inline")
            # a display formula wider than the panel scrolls on its own instead of being cut off at the edge
            formulas.append(f'<span class="display-math" style="display:block;overflow-x:auto">'
                            f'{mathml}</span>' if display else mathml)
        except Exception:
            formulas.append(f"<code>{html.escape(latex)}</code>")
        return f"\x00{len(formulas) - 1}\x00"

    body = markdown.markdown(MATH.sub(stash, text), extensions=["tables"])
    return re.sub("\x00(\\d+)\x00", lambda m: formulas[int(m.group(1))], body)
