"""Recordings that do not fill the disk: each session's runs under runs/<session>/, a disk budget per session
and one in all; over a budget, the oldest finished runs that nobody asked to keep are deleted first.

A run folder is kept when it holds the marker file KEPT (the page's "keep this run"); a run in progress is
never deleted. Only folders that look like runs (they hold run.rrd or summary.json) two levels under the
root are ever touched.
"""

import shutil
import threading
from dataclasses import dataclass, field
from pathlib import Path

KEPT = "KEPT"
MB = 1 << 20


def folder_bytes(folder: Path) -> int:
    total = 0
    for p in folder.iterdir():
        try:
            total += p.stat().st_size
        except OSError:  # deleted meanwhile
            pass
    return total


@dataclass(frozen=True)
class Usage:
    bytes: int
    runs: int
    kept: int

    def __str__(self) -> str:
        return f"{self.bytes / MB:.1f} MB in {self.runs} runs ({self.kept} kept)"


@dataclass
class RunStore:
    """The server's runs folder, shared by every session (thread-safe).

    The folder is scanned once; after that the store knows each run from `end()` (its files written), so that
    applying the budget costs no disk scan however many runs there are."""

    root: Path
    session_bytes: int = 200 * MB
    total_bytes: int = 2000 * MB
    active: set[Path] = field(default_factory=set)
    lock: threading.Lock = field(default_factory=threading.Lock)
    known: dict[Path, tuple[float, int]] | None = None  # run folder → (last written, bytes)

    def session_dir(self, session: str) -> Path:
        return self.root / session

    def begin(self, run_dir: Path) -> None:
        with self.lock:
            self.active.add(Path(run_dir))

    def end(self, run_dir: Path) -> None:
        """The run's files are written (or it left none): it joins the budget."""
        run_dir = Path(run_dir)
        measured = self._measure(run_dir)
        with self.lock:
            self.active.discard(run_dir)
            if self.known is not None and measured is not None:
                self.known[run_dir] = measured

    @staticmethod
    def _measure(run: Path) -> tuple[float, int] | None:
        files = [run / "run.rrd", run / "summary.json"]
        try:
            return max(f.stat().st_mtime for f in files if f.exists()), folder_bytes(run)
        except (ValueError, OSError):  # not a run folder (neither file), or deleted meanwhile
            return None

    def _scan(self) -> dict[Path, tuple[float, int]]:
        out = {}
        for session in self.root.iterdir() if self.root.exists() else ():
            if session.is_dir():
                for run in session.iterdir():
                    if (measured := self._measure(run)) is not None:
                        out[run] = measured
        return out

    def keep(self, run_dir: Path, kept: bool) -> None:
        """Exempt a run from deletion (a marker file in its folder), or give it back to the budget."""
        marker = Path(run_dir) / KEPT
        if kept:
            marker.write_text("kept from the page; the disk budget does not delete this run\n")
        else:
            marker.unlink(missing_ok=True)

    @staticmethod
    def is_kept(run_dir: Path) -> bool:
        return (Path(run_dir) / KEPT).exists()

    def runs(self, rescan: bool = False) -> list[tuple[float, int, Path]]:
        """(last written, bytes, folder) of every run under the root, oldest first (by its recording's time: keeping
        a run does not make it newer). The caller holds the lock, unless rescan (a fresh look at the disk)."""
        if rescan:
            return sorted(((w, b, p) for p, (w, b) in self._scan().items()), key=lambda r: (r[0], str(r[2])))
        if self.known is None:
            self.known = self._scan()
        return sorted(((w, b, p) for p, (w, b) in self.known.items()), key=lambda r: (r[0], str(r[2])))

    def usage(self) -> Usage:
        runs = self.runs(rescan=True)
        return Usage(sum(b for _, b, _ in runs), len(runs), sum(self.is_kept(p) for _, _, p in runs))

    def enforce(self) -> list[Path]:
        """Delete the oldest unkept finished runs until each session and the whole root are within budget."""
        with self.lock:
            runs = self.runs()
            deleted: list[Path] = []

            def deletable(path: Path) -> bool:
                return path not in self.active and not self.is_kept(path)

            per_session: dict[Path, int] = {}
            for _, size, path in runs:
                per_session[path.parent] = per_session.get(path.parent, 0) + size
            for _, size, path in runs:
                if per_session[path.parent] > self.session_bytes and deletable(path):
                    self._delete(path)
                    per_session[path.parent] -= size
                    deleted.append(path)
            total = sum(per_session.values())
            for _, size, path in runs:
                if total <= self.total_bytes:
                    break
                if path not in deleted and deletable(path):
                    self._delete(path)
                    total -= size
                    deleted.append(path)
            return deleted

    def _delete(self, path: Path) -> None:
        shutil.rmtree(path, ignore_errors=True)
        if self.known is not None:
            self.known.pop(path, None)
