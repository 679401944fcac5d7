"""What a teacher bounds for a class on one server (server.py's flags), with defaults that keep a 2-core machine
responsive."""

from dataclasses import dataclass


@dataclass(frozen=True)
class Limits:
    max_grid_points: int = 40_000  # the largest basis grid a page accepts (a lesson may allow fewer)
    max_run_s: float = 120.0  # seconds of computing one run may take; then it stops, its recording closed
    max_sessions: int = 60  # open tabs; one more is told the class is full
    session_disk_mb: float = 200.0  # recordings one tab may keep on disk
    disk_mb: float = 2000.0  # recordings all tabs together may keep
