"""Values that arrive from the page are checked at the server, whatever the widget allowed.

viser applies a client's GuiUpdateMessage to the handle before any callback runs, and a
message crafted by hand can carry anything its type casts to (NaN for a slider, an option
the dropdown never offered). `on_update` registers a callback that only sees values the
widget itself could have produced: a finite number within the slider's or number box's
bounds, one of the dropdown's options, a bool for a checkbox, a short text. Anything else
is put back to the last accepted value, told to the tab and logged in one line naming the control (repeats
counted, lab/ui/log.py).

`parse_number` reads what people type into a number box: 1e-5, 2.5E3, −3 (with a Unicode
minus), 0.5; anything else is refused with a message instead of being rewritten.
"""

import math
import re
from collections.abc import Callable
from typing import Any

import viser

from lab.common.text import cut
from lab.ui.log import refusals

MAX_TEXT = 500
NUMBER = re.compile(r"^[+-]?(\d+(\.\d*)?|\.\d+)([eE][+-]?\d+)?$")


def parse_number(text: str, integer: bool = False) -> float | int:
    """A typed number: decimal or scientific notation, an optional sign; ValueError naming what was typed."""
    t = str(text).strip().replace("−", "-").replace("\u2009", "").replace(" ", "")
    if not t:
        raise ValueError("empty: type a number, e.g. 0.5 or 1e-5")
    if not NUMBER.match(t):
        raise ValueError(f"{text!r} is not a number (write e.g. 0.5, -2.5, 1e-5 or 2.5E3)")
    value = float(t)
    if not math.isfinite(value):
        raise ValueError(f"{text!r} is too large")
    if integer:
        if value != int(value):
            raise ValueError(f"{text!r} is not a whole number")
        return int(value)
    return value


def refusal(handle, value) -> str | None:
    """Why a value could not have come from this widget, or None if it could."""
    if getattr(handle, "disabled", False):  # the page shows it greyed out: a crafted message
        return "is locked by the teacher"
    if isinstance(handle, viser.GuiButtonHandle):
        return None
    if isinstance(handle, viser.GuiCheckboxHandle):
        return None if isinstance(value, bool) else "must be on or off"
    if isinstance(handle, viser.GuiDropdownHandle):
        return None if value in handle.options else f"must be one of {list(handle.options)}"
    if isinstance(handle, viser.GuiTextHandle):
        return None if isinstance(value, str) and len(value) <= MAX_TEXT else f"at most {MAX_TEXT} characters"
    if isinstance(handle, (viser.GuiSliderHandle, viser.GuiNumberHandle)):
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            return "must be a finite number"
        lo, hi = handle.min, handle.max
        if (lo is not None and value < lo) or (hi is not None and value > hi):
            return f"must lie in [{lo:g}, {hi:g}]"
    return None


class Guard:
    """Registers checked callbacks for one session; `report(text)` shows a refusal in the page."""

    def __init__(self, report: Callable[[str], None], source: str = "page"):
        self.report, self.source = report, source
        self.accepted: dict[int, Any] = {}
        self.restoring = False

    def on_update(self, handle, callback: Callable[[Any], None], label: str | None = None,
                  refused: Callable[[str], None] | None = None) -> None:
        """Call `callback(event)` for each value the widget could have produced; refuse and restore the others
        (said by `refused(text)`, e.g. beside the control, and by the session's report)."""
        self.accepted[id(handle)] = handle.value
        name = label or getattr(handle, "label", "control")

        def checked(event) -> None:
            if self.restoring:
                return
            value = event.target.value
            reason = refusal(handle, value)
            if reason is None:
                self.accepted[id(handle)] = value
                callback(event)
                return
            self.restoring = True
            try:
                handle.value = self.accepted[id(handle)]
            finally:
                self.restoring = False
            shown = cut(value) if not isinstance(value, float) else f"{value:g}"
            text = f"{name}: {reason} (got {shown}); kept {cut(self.accepted[id(handle)])}"
            refusals.note(self.source, name, reason, value)
            if refused is not None:
                refused(text)
            self.report(text)

        if isinstance(handle, viser.GuiButtonHandle):
            handle.on_click(checked)
        else:
            handle.on_update(checked)
