"""What every reader checks of a file before and after it reads it: a regular file, unchanged."""

from __future__ import annotations

import os
import stat
from pathlib import Path

from ..errors import InputFileError, MissingFileError


def check_exists(path: Path) -> None:
    """Refuse, before any read, what is not a regular file.

    Missing, a directory, a FIFO, a device, a socket: reading those could hang or never end.

    Parameters
    ----------
    path : Path
        The file to read.

    Raises
    ------
    MissingFileError
        When nothing is there (or a broken symbolic link).
    InputFileError
        When it is a directory or not a regular file, or cannot be examined.
    """
    if not path.exists():
        if path.is_symlink():
            raise MissingFileError(f"{path}: a broken or looping symbolic link")
        raise MissingFileError(f"{path}: no such file")
    if path.is_dir():
        raise InputFileError(f"{path}: is a directory, not a file")
    try:
        mode = os.stat(path).st_mode
    except OSError as exc:
        raise InputFileError(f"{path}: cannot be read ({exc.strerror})") from None
    if not stat.S_ISREG(mode):
        kind = ("a FIFO (named pipe)" if stat.S_ISFIFO(mode) else "a socket" if stat.S_ISSOCK(mode)
                else "a character device" if stat.S_ISCHR(mode) else "a block device" if stat.S_ISBLK(mode)
                else "not a regular file")
        raise InputFileError(f"{path}: is {kind}, not a regular file; only regular files are read")


def stamp(path: Path) -> tuple[int, int] | None:
    """What tells that a file changed: size and modification time (ns).

    Parameters
    ----------
    path : Path
        The file.

    Returns
    -------
    tuple of int, or None
        ``(size, mtime_ns)``; None when the file cannot be examined.
    """
    try:
        st = os.stat(path)
    except OSError:
        return None
    return st.st_size, st.st_mtime_ns
