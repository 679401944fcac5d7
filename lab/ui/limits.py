"""What a teacher bounds for a class on one server, with defaults that keep a 2-core machine responsive.

The server's flags (--max-grid-points, --max-run-s, …) are these fields, their bounds and help texts.
"""

import argparse
import os

from pydantic import BaseModel, ConfigDict, Field, ValidationError


class Limits(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    # 50 000 points × 5 actions of the pendulum's fuzzy Q-iteration run to 1e-5 in about 0.8 s on a worker
    # (benchmarks/page_caps.py): a slider change is answered within a second.
    max_grid_points: int = Field(50_000, ge=4, description="largest basis grid a page accepts (a lesson may allow "
                                 "fewer)")
    max_run_s: float = Field(120.0, gt=0, description="seconds of computing one run may take in the page; then it "
                             "stops with a message, its recording closed")
    workers: int = Field(default_factory=lambda: os.cpu_count() or 1, ge=1, le=256,
                         description="worker processes that compute the runs (default: one per core)")
    max_sessions: int = Field(60, ge=1, description="tabs served at once; one more is told the lab is full")
    session_disk_mb: float = Field(200.0, gt=0, description="MB of recordings one tab may keep; over it, its oldest "
                                   "runs not kept go")
    disk_mb: float = Field(2000.0, gt=0, description="MB of recordings all tabs together may keep; runs marked "
                           "'keep this run' never go")


def flag(name: str) -> str:
    return "--" + name.replace("_", "-")


def add_flags(parser: argparse.ArgumentParser) -> None:
    for name, info in Limits.model_fields.items():
        kind = int if info.annotation is int else float
        default = info.get_default(call_default_factory=True)
        parser.add_argument(flag(name), type=kind, default=default, metavar="N",
                            help=f"{info.description} (default {default:g})")


def from_args(args: argparse.Namespace) -> Limits:
    """The limits of the parsed flags; a value out of range raises ValueError naming its flag."""
    try:
        return Limits(**{name: getattr(args, name) for name in Limits.model_fields})
    except ValidationError as err:
        e = err.errors()[0]
        raise ValueError(f"{flag(str(e['loc'][0]))}: {e['msg'].removeprefix('Input ').lower()} (got {e['input']})") \
            from None
