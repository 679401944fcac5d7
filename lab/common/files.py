"""A run's files: strict JSON, atomic writes, and the checks made before a run writes anything.

A reader (a grader, a teacher's script) never sees half a file: each is written to a
temporary name in the same folder and renamed over its final name once complete.
summary.json is strict JSON: a non-finite number (a diverged return) is written as null.
"""

import io
import json
import math
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np

MIN_FREE_BYTES = 64 << 20  # a run's summary, parameters and recording fit easily in this


class OutputError(OSError):
    """The output folder cannot take the run's files (full, unwritable): one line saying which folder and why."""


class BadOutput(OutputError):
    """The output path itself is wrong (empty, a file, a folder that already holds a run): invalid input."""


def finite_or_none(obj):
    """The object with NaN and ±inf replaced by None and numpy scalars and arrays as plain Python values."""
    if isinstance(obj, dict):
        return {str(k): finite_or_none(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [finite_or_none(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return finite_or_none(obj.tolist())
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def strict_json(obj) -> str:
    """JSON that any strict parser reads: no NaN or Infinity tokens."""
    return json.dumps(finite_or_none(obj), indent=2, allow_nan=False, default=str)


def write_atomic(path: Path, data: bytes) -> None:
    """Write `data` to a temporary file beside `path`, fsync it, and rename it over `path`."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def npz_bytes(arrays: dict[str, np.ndarray]) -> bytes:
    """The arrays as the bytes of an .npz file, no pickles (written atomically by the caller)."""
    buffer = io.BytesIO()
    np.savez(buffer, allow_pickle=False, **arrays)
    return buffer.getvalue()


def prepare_output(out: Path, force: bool = False) -> Path:
    """Create the run folder, or say in one line why it cannot be used.

    Refused: an empty path, a path that is (or lies under) a file, a folder that already holds a run
    (unless `force`), a folder that cannot be created or written, and a disk with less than
    MIN_FREE_BYTES free.
    """
    if str(out).strip() == "":
        raise BadOutput("--out: an empty path; name a folder, e.g. --out runs/my-run")
    out = Path(out)
    try:
        return _prepare(out, force)
    except OutputError:
        raise
    except OSError as err:
        raise BadOutput(f"--out {_short(out)}: cannot use it ({err.strerror or err})") from None


def _short(path: Path) -> str:
    text = str(path)
    return text if len(text) <= 80 else text[:60] + "…" + text[-16:]


def _prepare(out: Path, force: bool) -> Path:
    for parent in [out, *out.parents]:
        if parent.exists() and not parent.is_dir():
            where = "is" if parent == out else f"lies under {parent}, which is"
            raise BadOutput(f"--out {out}: {where} a file, not a folder")
    if (out / "summary.json").exists() and not force:
        raise BadOutput(f"--out {out}: already holds a run (summary.json); pass --force to overwrite it "
                          f"or choose another folder")
    existing = next(p for p in [out, *out.parents, Path(".")] if p.exists())
    usage = shutil.disk_usage(existing)
    if usage.total == 0:
        raise BadOutput(f"--out {out}: {existing} is a virtual file system (like /proc or /sys), not a disk")
    free = usage.free
    if free < MIN_FREE_BYTES:
        raise OutputError(f"--out {out}: only {free / 2**20:.1f} MiB free on its disk; a run needs at least "
                          f"{MIN_FREE_BYTES / 2**20:.0f} MiB")
    try:
        out.mkdir(parents=True, exist_ok=True)
        tempfile.NamedTemporaryFile(dir=out, prefix=".write-test-").close()
    except OSError as err:
        raise OutputError(f"--out {out}: cannot write there ({err.strerror or err})") from None
    return out


def prepare_runs_dir(runs_dir: Path) -> Path:
    """The server's --runs-dir: a folder it can write (created if need be)."""
    try:
        return prepare_output(runs_dir, force=True)
    except OutputError as err:
        raise type(err)(str(err).replace("--out", "--runs-dir", 1)) from None


def remove_if_empty(folder: Path) -> None:
    """Remove the folder if it holds nothing (a run that wrote nothing leaves no folder)."""
    try:
        Path(folder).rmdir()
    except OSError:
        pass
