"""A student's handed-in files, read as the grader (often root) must read what a student wrote: through directory
descriptors, no symbolic link followed at any step below the class folder, regular files only, a bounded size.

A student who replaces `bellman_backup.py` (or their whole folder) by a link to /etc/shadow, /dev/zero or a
classmate's file gets a clear refusal, and the grader reads nothing it should not.
"""

import os
import stat
from pathlib import Path

MAX_FILE = 2**20  # bytes of one handed-in file


class NotHandedIn(Exception):
    """The file cannot be used: one line for the student's feedback."""


def read(submissions: Path, student: str, file: str, limit: int = MAX_FILE) -> bytes:
    """The bytes of SUBMISSIONS/<student>/<file> (`file` may hold folders: a/b.py)."""
    parts = [student, *Path(file).parts]
    if any(p in ("", ".", "..") or "/" in p for p in parts):
        raise NotHandedIn(f"{file}: not a plain path inside the submission")
    nofollow = os.O_NOFOLLOW | os.O_CLOEXEC
    fd = os.open(submissions, os.O_RDONLY | os.O_DIRECTORY | os.O_CLOEXEC)
    try:
        for i, part in enumerate(parts):
            last = i == len(parts) - 1
            flags = os.O_RDONLY | nofollow | (os.O_NONBLOCK if last else os.O_DIRECTORY)
            try:
                child = os.open(part, flags, dir_fd=fd)
            except FileNotFoundError:
                raise NotHandedIn(f"no {file} in the submission") from None
            except OSError as err:
                what = "the submission folder" if i == 0 else file
                if err.errno in (40, 20):  # ELOOP: a symbolic link; ENOTDIR: a file where a folder should be
                    kind = "a symbolic link" if _is_link(fd, part) else "not a folder"
                    itself = "the folder itself" if i == 0 else "the file itself"
                    raise NotHandedIn(f"{what} is {kind}: hand in {itself}") from None
                raise NotHandedIn(f"{what} cannot be read ({os.strerror(err.errno)})") from None
            os.close(fd)
            fd = child
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            raise NotHandedIn(f"{file} is not a regular file")
        if info.st_size > limit:
            raise NotHandedIn(f"{file} has {info.st_size} bytes, more than the {limit} a handed-in file may have")
        data = os.read(fd, limit + 1)
        while len(data) <= limit:
            more = os.read(fd, limit + 1 - len(data))
            if not more:
                break
            data += more
        if len(data) > limit:
            raise NotHandedIn(f"{file} grew past the {limit} bytes a handed-in file may have")
        return data
    finally:
        os.close(fd)


def _is_link(dir_fd: int, name: str) -> bool:
    try:
        return stat.S_ISLNK(os.stat(name, dir_fd=dir_fd, follow_symlinks=False).st_mode)
    except OSError:
        return False
