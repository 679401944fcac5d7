"""Lessons: lab/lessons/NN-slug.toml (config + exposed controls) and NN-slug.md (narrative).

A lesson id is the slug without its number: `03-pendulum-fuzzy-q-iteration.toml` is
`pendulum-fuzzy-q-iteration`. An invalid lesson is rejected with one line naming the
file, the field and what is allowed.
"""

import re
import sys
import tomllib
import types
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from lab.common.text import TextFileError, read_text_file
from lab.package import LESSONS_DIR
from lab.spec.config import (
    ConfigError,
    ExperimentConfig,
    choices,
    describe_error,
    field_paths,
    make_config,
)
from lab.spec.sources import SourceEntry

NAME = re.compile(r"^(\d+)-([a-z0-9-]+)$")
DEFAULT_LESSON = "pendulum-fuzzy-q-iteration"


class Control(BaseModel):
    """A config field the learner may change in the page, with its slider range."""

    model_config = ConfigDict(extra="forbid")
    key: str = Field(description="dotted ExperimentConfig path, as for --set")
    min: float | None = None
    max: float | None = None
    step: float | None = None
    label: str | None = None
    widget: Literal["slider", "number"] | None = Field(None, description="slider (default when bounded) or a number box")
    options: list[str] | None = Field(None, description="the choices offered, when a lesson offers fewer than the "
                                      "field allows (e.g. two algorithms)")

    @model_validator(mode="after")
    def _known(self):
        if self.key not in field_paths():
            raise ValueError(f"control key {self.key!r} is not a config field")
        if self.options is not None:
            allowed = choices(self.key) or self.options
            bad = [o for o in self.options if o not in allowed]
            if not self.options or bad:
                raise ValueError(f"control {self.key!r}: options must be some of {list(allowed)}, got {self.options}")
        if self.min is not None and self.max is not None and not self.min <= self.max:
            raise ValueError(f"control {self.key!r}: min ({self.min:g}) must not exceed max ({self.max:g})")
        lo, hi = field_bounds(field_paths()[self.key])
        for end, v in (("min", self.min), ("max", self.max)):
            if v is not None and ((lo is not None and v < lo) or (hi is not None and v > hi)):
                raise ValueError(f"control {self.key!r}: {end} {v:g} lies outside the field's range "
                                 f"{page_range(lo, hi)}")
        return self

    def bounds(self) -> tuple[float | None, float | None]:
        """The page's range of this control: the lesson's min/max, else the config field's bounds."""
        lo, hi = field_bounds(field_paths()[self.key])
        return (self.min if self.min is not None else lo), (self.max if self.max is not None else hi)

    def check(self, value: Any) -> None:
        """The page accepts only what the lesson's control offers (the server checks it; the widget may not):
        numbers, and each number of a list, within `bounds()`; one of `options`. Raises ValueError."""
        if self.options is not None and isinstance(value, str):
            if value not in self.options:
                raise ValueError(f"must be one of {self.options} on this page (got {value!r})")
            return
        lo, hi = self.bounds()
        numbers = value if isinstance(value, list) else [value]
        for v in numbers:
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                continue  # booleans and texts are the config's to check
            if (lo is not None and v < lo) or (hi is not None and v > hi):
                raise ValueError(f"must lie in {page_range(lo, hi)} on this page (got {v:g}; `lab run` takes the field's "
                                 f"full range)")


def page_range(lo, hi) -> str:
    """A control's range on the page, written the same in its hint and in the message that refuses a value."""
    return f"[{lo:g}, {hi:g}]" if lo is not None and hi is not None else f"≥ {lo:g}" if lo is not None \
        else f"≤ {hi:g}" if hi is not None else ""


def field_bounds(info) -> tuple[float | None, float | None]:
    """(lower, upper) bounds of a pydantic field from its ge/gt/le/lt metadata."""
    from annotated_types import Ge, Gt, Le, Lt

    lo: float | None = None
    hi: float | None = None
    for m in info.metadata:
        if isinstance(m, (Ge, Gt)):
            lo = float(m.ge if isinstance(m, Ge) else m.gt)  # type: ignore[arg-type]
        if isinstance(m, (Le, Lt)):
            hi = float(m.le if isinstance(m, Le) else m.lt)  # type: ignore[arg-type]
    return lo, hi


class Lesson(BaseModel):
    """A lesson as NN-slug.toml gives it (its config, the controls the page shows, its view and its published numbers)
    with its narrative from NN-slug.md."""
    model_config = ConfigDict(extra="forbid")
    id: str
    number: int
    title: str
    summary: str = ""
    config: dict[str, Any]
    controls: list[Control] = []
    speed: Literal["1", "2", "5", "20", "100", "500", "max"] = Field(
        "max", description="iterations per second the page runs at first (max = as fast as it can)")
    page_max_grid_points: int = Field(50_000, ge=4, description="largest basis grid the page accepts (keeps it live)")
    view: str | None = Field(None, description="the page's view of this lesson (lab/ui/views: VIEWS); default: the "
                             "algorithm's (lab/spec/registry.py)")
    source: list[SourceEntry] = Field(default_factory=list, description="the course material's published numbers "
                                      "this lesson reproduces ([[source]] tables: lab/spec/sources.py)")
    fast: dict[str, Any] = Field(default_factory=dict, description="dotted-key overrides that shorten the lesson's "
                                 "run where only a few iterates of it are wanted (the test suite's): [fast] in the TOML")
    narrative: str = ""
    path: Path

    def experiment_config(self, overrides: dict[str, Any] | None = None) -> ExperimentConfig:
        """The lesson's config with `overrides` (dotted keys, as `--set`) applied and checked (ConfigError naming the
        key)."""
        return make_config(self.config, overrides)


def read_named(path: Path, model: type[BaseModel], text_field: str, example: str):
    """NN-slug.toml (+ NN-slug.md as `text_field`) validated as `model`, with its id, number and path; ConfigError
    naming the file and the field."""
    path = Path(path)
    m = NAME.match(path.stem)
    if not m:
        raise ConfigError(f"{path.name}: files are named NN-slug.toml (e.g. {example})")
    try:
        data = tomllib.loads(read_text_file(path))
        md = path.with_suffix(".md")
        text = read_text_file(md) if md.exists() or md.is_symlink() else ""
    except TextFileError as err:
        raise ConfigError(str(err)) from None
    except tomllib.TOMLDecodeError as err:
        raise ConfigError(f"{path}: {err}") from None
    except RecursionError:
        raise ConfigError(f"{path}: tables or arrays nested too deeply to read") from None
    try:
        return model(id=m.group(2), number=int(m.group(1)), path=path, **{text_field: text}, **data)
    except ValidationError as err:
        raise ConfigError(f"{path.name}: {describe_error(err)}") from None
    except TypeError as err:
        raise ConfigError(f"{path.name}: {err}") from None


def load(path: Path) -> Lesson:
    """The lesson of a TOML file, its narrative beside it, its config checked (ConfigError naming the file and the
    key)."""
    path = Path(path)
    lesson = read_named(path, Lesson, "narrative", "03-pendulum-fuzzy-q-iteration.toml")
    try:
        lesson.experiment_config()
    except ConfigError as err:
        raise ConfigError(f"{path.name}: config.{err}") from None
    return lesson


def all_lessons(folder: Path = LESSONS_DIR) -> list[Lesson]:
    """Every lesson of `folder`, in the course's order (their numbers)."""
    return sorted((load(p) for p in folder.glob("*.toml")), key=lambda lesson: lesson.number)


def resolve(ref: str, folder: Path = LESSONS_DIR) -> Lesson:
    """A lesson by id, by NN-slug, or by path to a .toml file."""
    return find(ref, folder, load, "lesson")


def find(ref: str, folder: Path, load_file, what: str):
    """The NN-slug.toml of `folder` whose slug or stem is `ref` (or the file `ref` itself), loaded."""
    p = Path(ref)
    if p.suffix == ".toml":
        if not p.exists():
            raise ConfigError(f"no {what} file {ref}")
        return load_file(p)
    for path in folder.glob("*.toml"):
        m = NAME.match(path.stem)
        if m and ref in (m.group(2), path.stem):
            return load_file(path)
    ids = [NAME.match(p.stem).group(2) for p in sorted(folder.glob("*.toml")) if NAME.match(p.stem)]
    raise ConfigError(f"unknown {what} {ref!r}; known {what}s: {', '.join(ids)}")


class _Lessons(types.ModuleType):
    """This package, callable: `lab.lessons()` is every lesson in the course's order (the lab from Python)."""

    def __call__(self, folder: Path = LESSONS_DIR) -> list[Lesson]:
        return all_lessons(folder)


sys.modules[__name__].__class__ = _Lessons
