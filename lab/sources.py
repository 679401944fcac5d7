"""The course material's published numbers beside a run's own: a lesson's `[[source]]` entries.

Each entry names a quantity the source publishes (a number, a vector, a matrix or a table of them, or a
word such as "not stabilized"), where it is published, and where the run has the same quantity: `lab`, a
path into the run's summary.json. `compare` resolves the paths against a finished run's summary and gives
summary.json's `source` block (DESIGN.md): per entry `quantity`, `published`, `lab`, `unit`, `note`, and the
`difference` (lab − published; the largest absolute entry for arrays), whether it lies within `tolerance`,
and the settings of the run that differ from the source's.

Paths: dotted names, list indices (`history[-1].delta`), slices (`q_tables[0:6]`) and the first list item
that satisfies a comparison (`history[delta<=1].k`: the first iterate whose delta is at most 1).
`iterates.50.W_V` reads the parameters the run kept of iterate 50 (Run keeps the iterates such paths name).
"""

import math
import re
from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, field_validator

SEGMENT = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*|\d+)((?:\[[^\]]*\])*)$")
SELECTOR = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_]*)\s*(<=|>=|==|=|<|>)\s*(-?[0-9.eE+-]+)\s*$")
ITERATE_PATH = re.compile(r"^iterates\.(\d+)\.")


class SourceEntry(BaseModel):
    """One published number (or array, or word) and where the run has its own."""

    model_config = ConfigDict(extra="forbid")
    quantity: str = Field(description="what is published, in words")
    published: float | str | list = Field(description="the source's value: a number, nested lists of numbers "
                                          "(a vector, matrix or table; null where the source has no entry), or a "
                                          "word such as 'not stabilized'")
    unit: str = ""
    cite: str = Field(description="where the source publishes it: document, section, slide or table")
    lab: str | None = Field(None, description="where the run has it: a path into summary.json (lab/sources.py); "
                            "none when the run does not produce the quantity")
    tolerance: float | None = Field(None, ge=0, description="the run agrees when |lab − published| ≤ tolerance "
                                    "(the largest entry for arrays)")
    note: str = Field("", description="why the run's value differs from the source's, where it does")
    setting: dict[str, Any] = Field(default_factory=dict, description="the config values (dotted keys) the "
                                    "source used; a run with other values is told that it is not the "
                                    "source's experiment")

    @field_validator("lab")
    @classmethod
    def _parses(cls, path: str | None) -> str | None:
        if path is not None:
            for segment in path.split("."):
                name, selectors = _segment(segment)
                for s in selectors:
                    _selector(s)
        return path


class SourcePathError(ValueError):
    pass


def _segment(segment: str) -> tuple[str, list[str]]:
    m = SEGMENT.match(segment)
    if not m:
        raise SourcePathError(f"{segment!r} is not a name with optional [index], [a:b] or [field<=value]")
    return m.group(1), re.findall(r"\[([^\]]*)\]", m.group(2))


def _selector(text: str):
    """An index, a slice, or a (field, comparison, value) test on list items."""
    if re.fullmatch(r"\s*-?\d+\s*", text):
        return int(text)
    if re.fullmatch(r"\s*-?\d*\s*:\s*-?\d*\s*", text):
        a, b = (int(p) if p.strip() else None for p in text.split(":"))
        return slice(a, b)
    m = SELECTOR.match(text)
    if not m:
        raise SourcePathError(f"[{text}] is not an index, a slice a:b or a test such as [delta<=1]")
    return m.group(1), m.group(2), float(m.group(3))


def _holds(value, op: str, bound: float) -> bool:
    if not isinstance(value, (int, float)) or isinstance(value, bool) or value is None:
        return False
    return {"<=": value <= bound, ">=": value >= bound, "<": value < bound, ">": value > bound,
            "=": value == bound, "==": value == bound}[op]


def resolve(summary: dict, path: str):
    """The value at `path` in a summary, or None where the run has none (a missing key, no matching item)."""
    node: Any = summary
    for segment in path.split("."):
        name, selectors = _segment(segment)
        if isinstance(node, dict):
            node = node.get(name)
        elif isinstance(node, list) and name.isdigit() and int(name) < len(node):
            node = node[int(name)]
        else:
            return None
        for text in selectors:
            if not isinstance(node, list):
                return None
            s = _selector(text)
            if isinstance(s, int):
                node = node[s] if -len(node) <= s < len(node) else None
            elif isinstance(s, slice):
                node = node[s]
            else:
                field, op, bound = s
                node = next((item for item in node if isinstance(item, dict) and _holds(item.get(field), op, bound)),
                            None)
            if node is None:
                return None
    return node


def wanted_iterates(entries) -> set[int]:
    """The iterates whose parameters the entries read (`iterates.N.…`): the run keeps those."""
    return {int(m.group(1)) for e in entries if e.lab and (m := ITERATE_PATH.match(e.lab))}


def _numbers(value) -> np.ndarray | None:
    """A published or measured value as a float array (None entries as NaN), or None for a word or a ragged list."""
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return None
    try:
        return np.array(value, dtype=float) if not isinstance(value, list) else \
            np.array(_none_to_nan(value), dtype=float)
    except (TypeError, ValueError):
        return None


def _none_to_nan(value):
    if isinstance(value, list):
        return [_none_to_nan(v) for v in value]
    return math.nan if value is None or isinstance(value, str) else value


def difference(published, lab) -> float | None:
    """lab − published for numbers; the largest |lab − published| over the entries both have for arrays of one
    shape; None where they cannot be compared (a word, a missing value, another shape)."""
    p, v = _numbers(published), _numbers(lab)
    if p is None or v is None or p.shape != v.shape:
        return None
    d = v - p
    both = np.isfinite(d)
    if not both.any():
        return None
    return float(d) if d.ndim == 0 else float(np.abs(d[both]).max())


def config_value(config: dict, key: str):
    node: Any = config
    for part in key.split("."):
        if not isinstance(node, dict) or part not in node:
            return None
        node = node[part]
    return node


def _same(a, b) -> bool:
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    if isinstance(a, (int, float)) and isinstance(b, (int, float)) and not isinstance(a, bool):
        return math.isclose(float(a), float(b), rel_tol=1e-9, abs_tol=1e-12)
    return a == b


def setting_changes(entry: SourceEntry, config: dict) -> list[str]:
    """The source's settings this run does not have, as 'key = run's (source: source's)'."""
    return [f"{key} = {config_value(config, key)} (source: {value})" for key, value in entry.setting.items()
            if not _same(config_value(config, key), value)]


def compare(entries, summary: dict) -> list[dict]:
    """summary.json's `source` block: each entry with the run's value beside the published one."""
    out = []
    for e in entries:
        lab = resolve(summary, e.lab) if e.lab else None
        diff = difference(e.published, lab)
        changes = setting_changes(e, summary.get("config", {}))
        out.append({"quantity": e.quantity, "published": e.published, "lab": lab, "unit": e.unit, "note": e.note,
                    "cite": e.cite, "difference": diff, "tolerance": e.tolerance,
                    "agrees": None if diff is None or e.tolerance is None else abs(diff) <= e.tolerance,
                    "setting_differs": changes})
    return out
