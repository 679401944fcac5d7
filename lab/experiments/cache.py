"""Results computed once per problem and kept on disk, shared by every run, tab and worker of a server.

`cached(kind, settings, compute)`: the arrays stored under `cache_dir()/kind/` for these settings (one .npz
named by their hash, the settings inside it), else `compute()`'s, written there atomically. One process computes a
given entry at a time (a lock file beside it; the others wait, then read it). A damaged or mismatched file is
computed again; only the `keep` most recently used entries of a kind stay.
"""

import fcntl
import hashlib
import json
import os
import zipfile
from collections.abc import Callable
from pathlib import Path

import numpy as np

from lab.common.files import npz_bytes, write_atomic

MAX_CACHED = 64


def cache_dir() -> Path:
    """Where results are kept: $BELLMAN_LAB_CACHE, else ~/.cache/bellman-lab."""
    root = os.environ.get("BELLMAN_LAB_CACHE")
    return Path(root) if root else Path.home() / ".cache" / "bellman-lab"


def key_of(settings: dict) -> str:
    return hashlib.sha256(json.dumps(settings, sort_keys=True).encode()).hexdigest()[:24]


def cached(kind: str, settings: dict, compute: Callable[[], dict[str, np.ndarray]],
           keep: int = MAX_CACHED, wait: bool = True) -> dict[str, np.ndarray]:
    """`wait=False`: when another process is computing the entry, compute it here too rather than wait for it
    (a caller whose wait could hold up that very computation: a worker that its jobs need)."""
    folder = cache_dir() / kind
    folder.mkdir(parents=True, exist_ok=True)
    key = key_of(settings)
    path = folder / f"{key}.npz"
    with open(folder / f"{key}.lock", "w") as lock:
        try:
            fcntl.flock(lock, fcntl.LOCK_EX if wait else fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            pass  # computed here as well; the rename below keeps either result whole
        arrays = load(path, settings)
        if arrays is None:
            arrays = compute()
            write_atomic(path, npz_bytes({**arrays, "settings": np.array(json.dumps(settings, sort_keys=True))}))
            prune(folder, keep)
        else:
            os.utime(path)  # recently used
    return arrays


def load(path: Path, settings: dict) -> dict[str, np.ndarray] | None:
    try:
        with np.load(path) as f:
            if json.loads(str(f["settings"])) != json.loads(json.dumps(settings, sort_keys=True)):
                return None  # a hash collision or a hand-edited file: recompute
            return {name: f[name] for name in f.files if name != "settings"}
    except (OSError, KeyError, ValueError, EOFError, zipfile.BadZipFile):  # a damaged file: computed again
        return None


def prune(folder: Path, keep: int = MAX_CACHED) -> None:
    """A server runs for days and a class tries many settings: only the `keep` most recently used entries stay."""
    files = sorted(folder.glob("*.npz"), key=lambda p: p.stat().st_mtime, reverse=True)
    for old in files[keep:]:
        old.unlink(missing_ok=True)
        old.with_suffix(".lock").unlink(missing_ok=True)
