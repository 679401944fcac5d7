"""Text a person typed or a file held, made safe to read and to echo: bounded files, values cut to one short line.

An error message names the control and what is allowed; it quotes what was given only as far as a person needs
to recognize it (a 1 MB value or a 100 000-digit number is shown by its start and its size).
"""

import os
import stat
from pathlib import Path

MAX_ECHO = 60  # characters of a value an error message quotes
MAX_TEXT_FILE = 2**20  # bytes of a lesson's or an assignment's file


def cut(value, limit: int = MAX_ECHO) -> str:
    """A value as one short line: its text (repr for non-strings), cut with its length said."""
    try:
        text = value if isinstance(value, str) else repr(value)
    except (ValueError, RecursionError):  # an int past Python's digit limit, a list nested past the recursion limit
        text = f"<a {type(value).__name__} too large to show>"
    text = " ".join(text.split())
    return text if len(text) <= limit else f"{text[:limit - 1]}… ({len(text)} characters)"


class TextFileError(ValueError):
    """The file cannot be read as a small UTF-8 text: one line saying which and why."""


def read_text_file(path: Path, limit: int = MAX_TEXT_FILE) -> str:
    """A small UTF-8 text file: regular (not a folder, a device, a pipe), at most `limit` bytes, never read past it
    (a link to /dev/zero is refused before any read)."""
    path = Path(path)
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | os.O_CLOEXEC)
    except IsADirectoryError:
        raise TextFileError(f"{path}: is a folder, not a file") from None
    except OSError as err:
        raise TextFileError(f"{path}: {err.strerror or err}") from None
    try:
        info = os.fstat(fd)
        if stat.S_ISDIR(info.st_mode):
            raise TextFileError(f"{path}: is a folder, not a file")
        if not stat.S_ISREG(info.st_mode):
            raise TextFileError(f"{path}: not a regular file (a device, a pipe or a socket)")
        if info.st_size > limit:
            raise TextFileError(f"{path}: {info.st_size} bytes, more than the {limit} such a file may have")
        data = os.read(fd, limit + 1)
    finally:
        os.close(fd)
    if len(data) > limit:
        raise TextFileError(f"{path}: more than the {limit} bytes such a file may have")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as err:
        raise TextFileError(f"{path}: not UTF-8 text (byte {err.start} is {data[err.start]:#04x}); save it as "
                            "UTF-8") from None
