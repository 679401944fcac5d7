"""The base of every settings model: strict pydantic data whose reads can be counted.

An algorithm's own options are a `Settings` model beside it (its `section` is the config key they sit under, e.g.
`mpc.horizon`); the registry collects the sections its entries declare and lab/spec/config.py merges them into the
run's config. The CLI's `--set` keys and the page's sliders come from the same fields.
"""

import contextlib
from collections.abc import Iterator
from typing import Annotated, ClassVar

from pydantic import BaseModel, ConfigDict, Field

MAX_WEIGHT = 1e6

Weight = Annotated[float, Field(ge=0, le=MAX_WEIGHT)]  # a cost weight (Q's diagonal, R)
Gain = Annotated[float, Field(ge=-1e4, le=1e4)]  # an entry of a feedback gain

_read: set[tuple[type, str]] | None = None  # while `tracking()` is active: (model class, field) of every read


class Strict(BaseModel):
    """No unknown keys, no NaN or ±inf anywhere (lists included), no silent coercion (true is not 1, "3" is not 3)."""

    model_config = ConfigDict(extra="forbid", validate_assignment=True, strict=True, allow_inf_nan=False)

    def __getattribute__(self, name: str):
        if _read is not None and name[:1] != "_" and name in type(self).__pydantic_fields__:
            _read.add((type(self), name))
        return super().__getattribute__(name)


class Settings(Strict):
    """An algorithm's (or a family's) own options: the config section named `section`, every field defaulted."""

    section: ClassVar[str]


@contextlib.contextmanager
def tracking() -> Iterator[set[tuple[type, str]]]:
    """(model class, field name) of every field of a `Strict` model read while the block runs."""
    global _read
    outer, _read = _read, set()
    try:
        yield _read
    finally:
        _read = outer
