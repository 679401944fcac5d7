"""The course material's published numbers beside a run's own: a lesson's `[[source]]` entries.

Each entry names a quantity the source publishes (a number, a vector, a matrix or a table of them, or a
word such as "not stabilized"), where it is published, and where the run has the same quantity: `lab`, a
path into the run's summary.json. `compare` resolves the paths against a finished run's summary and gives
summary.json's `source` block (DESIGN.md): per entry `quantity`, `published`, `lab`, `unit`, `note`, and the
`difference` (lab − published; the largest absolute entry for arrays, over the entries both have), the entries
only one of them has (`one_sided`), whether the run agrees (within `tolerance`, no one-sided entry), and the
settings of the run that differ from the source's.

Paths: dotted names, list indices (`history[-1].delta`), slices (`q_tables[0:6]`) and the first list item
that satisfies a comparison (`history[delta<=1].k`: the first iterate whose delta is at most 1;
`history[label=rbf]`: the first whose label is rbf) and every item (`cost_table[*].J_lqr`: a table's column).
`iterates.50.W_V` reads the parameters the run kept of iterate 50 (Run keeps the iterates such paths name).
"""

import math
import re
from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, field_validator

SEGMENT = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*|\d+)((?:\[[^\]]*\])*)$")
SELECTOR = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_]*)\s*(<=|>=|==|=|<|>)\s*(-?[0-9.eE+-]+|[A-Za-z_][\w -]*)\s*$")
ITERATE_PATH = re.compile(r"^iterates\.(\d+)\.")
DOT = re.compile(r"\.(?![^\[]*\])")  # a dot between segments, not one inside [delta<0.1]


def segments(path: str) -> list[str]:
    """A source path cut at its dots, the dots inside [...] kept ('iterates[delta<0.1].k' → two segments)."""
    return DOT.split(path)


class SourceEntry(BaseModel):
    """One published number (or array, or word) and where the run has its own."""

    model_config = ConfigDict(extra="forbid")
    quantity: str = Field(description="what is published, in words")
    published: float | str | list = Field(description="the source's value: a number, nested lists of numbers "
                                          "(a vector, matrix or table; null where the source has no entry), or a "
                                          "word such as 'not stabilized'")
    unit: str = ""
    cite: str = Field(description="where the source publishes it: document, section, slide or table")
    lab: str | None = Field(None, description="where the run has it: a path into summary.json (lab/spec/sources.py); "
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
            for segment in segments(path):
                name, selectors = _segment(segment)
                for s in selectors:
                    _selector(s)
        return path


class SourcePathError(ValueError):
    """A `[[source]]` entry's path into summary.json that does not parse (said with the segment and what is allowed)."""
    pass


def _segment(segment: str) -> tuple[str, list[str]]:
    m = SEGMENT.match(segment)
    if not m:
        raise SourcePathError(f"{segment!r} is not a name with optional [index], [a:b] or [field<=value]")
    return m.group(1), re.findall(r"\[([^\]]*)\]", m.group(2))


def _selector(text: str):
    """An index, a slice, or a (field, comparison, value) test on list items."""
    if text.strip() == "*":
        return "*"
    if re.fullmatch(r"\s*-?\d+\s*", text):
        return int(text)
    if re.fullmatch(r"\s*-?\d*\s*:\s*-?\d*\s*", text):
        a, b = (int(p) if p.strip() else None for p in text.split(":"))
        return slice(a, b)
    m = SELECTOR.match(text)
    if not m:
        raise SourcePathError(f"[{text}] is not an index, a slice a:b or a test such as [delta<=1] or [label=rbf]")
    field, op, value = m.groups()
    try:
        return field, op, float(value)
    except ValueError:
        if op not in ("=", "=="):
            raise SourcePathError(f"[{text}]: a word is compared with = only") from None
        return field, op, value.strip()


def _holds(value, op: str, bound) -> bool:
    if isinstance(bound, str):
        return value == bound
    if not isinstance(value, (int, float)) or isinstance(value, bool) or value is None:
        return False
    return {"<=": value <= bound, ">=": value >= bound, "<": value < bound, ">": value > bound,
            "=": value == bound, "==": value == bound}[op]


def resolve(summary: dict, path: str):
    """The value at `path` in a summary, or None where the run has none (a missing key, no matching item)."""
    return _walk(summary, segments(path))


def _walk(node, rest: list[str]):
    for n, segment in enumerate(rest):
        name, selectors = _segment(segment)
        if isinstance(node, dict):
            node = node.get(name)
        elif isinstance(node, list) and name.isdigit() and int(name) < len(node):
            node = node[int(name)]
        else:
            return None
        for m, text in enumerate(selectors):
            if not isinstance(node, list):
                return None
            if text.strip() == "*":  # each item: the rest of the path on every one of them (a table's column)
                after = "".join(f"[{t}]" for t in selectors[m + 1:])
                tail = ([f"{name}{after}"] if after else []) + rest[n + 1:]
                return [_walk({name: item}, tail) if after else _walk(item, rest[n + 1:]) for item in node]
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


def one_sided(published, lab) -> list[int]:
    """The (flat) positions of an array where only one of the two has a number (e.g. a condition the source's
    controller stabilizes and the run's does not): a disagreement that `difference` cannot measure."""
    p, v = _numbers(published), _numbers(lab)
    if p is None or v is None or p.shape != v.shape or p.ndim == 0:
        return []
    return [int(i) for i in np.flatnonzero(np.isfinite(p.ravel()) != np.isfinite(v.ravel()))]


def config_value(config: dict, key: str):
    """The value of a dotted key in a config as a dict (summary.json's), None if it is not there."""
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
        diff, only = difference(e.published, lab), one_sided(e.published, lab)
        changes = setting_changes(e, summary.get("config", {}))
        agrees = None if diff is None or e.tolerance is None else abs(diff) <= e.tolerance and not only
        out.append({"quantity": e.quantity, "published": e.published, "lab": lab, "unit": e.unit, "note": e.note,
                    "cite": e.cite, "difference": diff, "tolerance": e.tolerance, "agrees": agrees,
                    "one_sided": only, "setting_differs": changes})
    return out
