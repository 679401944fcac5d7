"""Lessons: lessons/NN-slug.toml (config + exposed controls) and NN-slug.md (narrative).

A lesson id is the slug without its number: `03-pendulum-fuzzy-q-iteration.toml` is
`pendulum-fuzzy-q-iteration`. An invalid lesson is rejected with one line naming the
file, the field and what is allowed.
"""

import re
import tomllib
from pathlib import Path
from typing import Any, Literal, get_args, get_origin

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from lab import LESSONS_DIR
from lab.config import ConfigError, ExperimentConfig, describe_error, field_paths, make_config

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
            annotation = field_paths()[self.key].annotation
            allowed = get_args(annotation) if get_origin(annotation) is Literal else self.options
            bad = [o for o in self.options if o not in allowed]
            if not self.options or bad:
                raise ValueError(f"control {self.key!r}: options must be some of {list(allowed)}, got {self.options}")
        return self


class Lesson(BaseModel):
    model_config = ConfigDict(extra="forbid")
    id: str
    number: int
    title: str
    summary: str = ""
    config: dict[str, Any]
    controls: list[Control] = []
    speed: Literal["1", "2", "5", "20", "100", "500", "max"] = Field(
        "max", description="iterations per second the page runs at first (max = as fast as it can)")
    page_max_grid_points: int = Field(40_000, ge=4, description="largest basis grid the page accepts (keeps it live)")
    narrative: str = ""
    path: Path

    def experiment_config(self, overrides: dict[str, Any] | None = None) -> ExperimentConfig:
        return make_config(self.config, overrides)


def load(path: Path) -> Lesson:
    path = Path(path)
    m = NAME.match(path.stem)
    if not m:
        raise ConfigError(f"{path.name}: lesson files are named NN-slug.toml (e.g. 03-pendulum-fuzzy-q-iteration.toml)")
    try:
        data = tomllib.loads(path.read_text())
    except (OSError, tomllib.TOMLDecodeError) as err:
        raise ConfigError(f"{path}: {err}") from None
    md = path.with_suffix(".md")
    try:
        lesson = Lesson(id=m.group(2), number=int(m.group(1)), path=path,
                        narrative=md.read_text() if md.exists() else "", **data)
    except ValidationError as err:
        raise ConfigError(f"{path.name}: {describe_error(err)}") from None
    except TypeError as err:
        raise ConfigError(f"{path.name}: {err}") from None
    try:
        lesson.experiment_config()
    except ConfigError as err:
        raise ConfigError(f"{path.name}: config.{err}") from None
    return lesson


def all_lessons(folder: Path = LESSONS_DIR) -> list[Lesson]:
    return sorted((load(p) for p in folder.glob("*.toml")), key=lambda lesson: lesson.number)


def resolve(ref: str, folder: Path = LESSONS_DIR) -> Lesson:
    """A lesson by id, by NN-slug, or by path to a .toml file."""
    p = Path(ref)
    if p.suffix == ".toml":
        if not p.exists():
            raise ConfigError(f"no lesson file {ref}")
        return load(p)
    for path in folder.glob("*.toml"):
        m = NAME.match(path.stem)
        if m and ref in (m.group(2), path.stem):
            return load(path)
    ids = [NAME.match(p.stem).group(2) for p in sorted(folder.glob("*.toml")) if NAME.match(p.stem)]
    raise ConfigError(f"unknown lesson {ref!r}; known lessons: {', '.join(ids)}")
