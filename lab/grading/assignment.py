"""Assignments: lab/assignments/NN-slug.toml (its lesson and tasks) + NN-slug.md (the students' hand-out), and
NN-slug/reference/ (a complete submission: what one student's folder holds).

A task is `settings` (the student's file has a `[task-id]` table of `--set` keys, among those the task allows)
or `code` (the student's `.py` file defines the function the task names, lab/grading/plugins.py). Its rubric
lists checks (lab/grading/rubric.py) with their points and parameters. Invalid files are rejected with one line
naming the file, the field and what is allowed, as lessons are.
"""

import inspect
import re
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, PrivateAttr, model_validator

from lab.grading.plugins import PLUGINS
from lab.grading.rubric import CHECKS
from lab.lessons import Lesson, find, read_named, resolve
from lab.package import PACKAGE_DIR
from lab.spec.config import ConfigError, field_paths

ASSIGNMENTS_DIR = PACKAGE_DIR / "assignments"
SLUG = re.compile(r"^[a-z0-9][a-z0-9-]*$")


class RubricItem(BaseModel):
    """One check and its points; any other field is a parameter of the check."""

    model_config = ConfigDict(extra="allow")
    check: str
    points: float = Field(gt=0)

    @property
    def params(self) -> dict[str, Any]:
        """The item's parameters: every key of its TOML entry besides `check` and `points` (e.g. `seconds` of
        time_to_goal)."""
        return dict(self.model_extra or {})

    @model_validator(mode="after")
    def _known(self):
        if self.check not in CHECKS:
            raise ValueError(f"check {self.check!r} is not a rubric check; allowed: {', '.join(CHECKS)}")
        wanted = [p for p in inspect.signature(CHECKS[self.check]).parameters if p != "ev"]
        if sorted(self.params) != sorted(wanted):
            raise ValueError(f"check {self.check!r} takes the parameters {wanted or 'none'}, got {sorted(self.params)}")
        return self


class Task(BaseModel):
    """One task of an assignment: the student's settings for a lesson (kind "settings", in settings.toml) or a function
    they write (kind "code", in NAME.py), with its limits and its rubric."""
    model_config = ConfigDict(extra="forbid")
    id: str
    title: str
    kind: Literal["settings", "code"]
    lesson: str | None = Field(None, description="the lesson its runs are of (default: the assignment's)")
    file: str = Field(description="the file of the student's folder it reads: settings.toml, or NAME.py")
    allowed: list[str] = Field([], description="settings: the --set keys a student may give")
    function: str | None = Field(None, description=f"code: the function to write, one of {', '.join(PLUGINS)}")
    set: dict[str, Any] = Field({}, description="--set keys of the assignment's own, applied to the task's runs")
    time_limit_s: float = Field(60.0, gt=0, le=3600)
    memory_mb: int = Field(2048, ge=256, le=65536)
    tol: float = Field(1e-9, gt=0, description="code: the fixed cases' tolerance (relative to the answer's size)")
    rubric: list[RubricItem] = Field(min_length=1)

    @property
    def points(self) -> float:
        """The points of its rubric, all items together."""
        return sum(item.points for item in self.rubric)

    @model_validator(mode="after")
    def _consistent(self):
        if not SLUG.match(self.id):
            raise ValueError(f"task id {self.id!r}: lower-case letters, digits and dashes")
        for key in [*self.allowed, *self.set]:
            if key not in field_paths():
                raise ValueError(f"task {self.id}: {key!r} is not a config key")
        if self.kind == "code":
            if self.function not in PLUGINS:
                raise ValueError(f"task {self.id}: function must be one of {', '.join(PLUGINS)}")
            if self.file != f"{self.function}.py":
                raise ValueError(f"task {self.id}: a code task reads {self.function}.py")
        elif self.function is not None or not self.allowed:
            raise ValueError(f"task {self.id}: a settings task names the keys it allows and no function")
        return self


class Assignment(BaseModel):
    """An assignment as lab/assignments/NN-slug.toml gives it: its lesson, its tasks and its handout (NN-slug.md); its
    reference solutions in NN-slug/reference/."""
    model_config = ConfigDict(extra="forbid")
    id: str
    number: int
    title: str
    lesson: str
    tasks: list[Task] = Field(min_length=1)
    handout: str = ""
    path: Path
    _lessons: dict[str, Lesson] = PrivateAttr(default_factory=dict)  # read once: a class asks for them per task

    @property
    def points(self) -> float:
        """The points of every task together."""
        return sum(t.points for t in self.tasks)

    @property
    def reference(self) -> Path:
        """The folder of the lab's own solutions (a student folder that earns full marks)."""
        return self.path.with_suffix("") / "reference"

    def lesson_of(self, task: Task) -> Lesson:
        """The lesson the task's runs are of (its own, else the assignment's), read once."""
        ref = task.lesson or self.lesson
        if ref not in self._lessons:
            self._lessons[ref] = resolve(ref)
        return self._lessons[ref]

    @model_validator(mode="after")
    def _unique(self):
        ids = [t.id for t in self.tasks]
        if len(set(ids)) != len(ids):
            raise ValueError("task ids must differ")
        return self


def load(path: Path) -> Assignment:
    """The assignment of a TOML file, its handout beside it; every task's `set` is checked against its lesson's config
    (ConfigError naming the file, the task and the key)."""
    path = Path(path)
    a = read_named(path, Assignment, "handout", "01-fuzzy-q-iteration.toml")
    for task in a.tasks:
        try:
            resolve(task.lesson or a.lesson).experiment_config(task.set)
        except ConfigError as err:
            raise ConfigError(f"{path.name}: task {task.id}: set.{err}") from None
    return a


def all_assignments(folder: Path = ASSIGNMENTS_DIR) -> list[Assignment]:
    """Every assignment of `folder`, in the order of their numbers."""
    return sorted((load(p) for p in folder.glob("*.toml")), key=lambda a: a.number)


def resolve_assignment(ref: str, folder: Path = ASSIGNMENTS_DIR) -> Assignment:
    """An assignment by id, by NN-slug, or by path to a .toml file."""
    return find(ref, folder, load, "assignment")
