"""Readers: every format gives a :class:`Channel` (samples, fs, name)."""

from __future__ import annotations

from pathlib import Path

from ..errors import InputFileError, MissingFileError
from ._channel import Channel
from .csvfile import read_csv
from .npyfile import read_npy

__all__ = ["Channel", "read_signal", "read_csv", "read_npy", "READERS"]

READERS = {".csv": read_csv, ".txt": read_csv, ".npy": read_npy}


def check_exists(path: Path) -> None:
    if not path.exists():
        raise MissingFileError(f"{path}: no such file")
    if path.is_dir():
        raise InputFileError(f"{path}: is a directory, not a file")


def read_signal(path, *, column=None, fs=None) -> Channel:
    """Read one channel from a file, choosing the reader by the file's extension.

    Parameters
    ----------
    path : str or Path
        ``.csv`` (header row; a ``time``/``t`` column gives the sampling) or ``.npy``.
    column : str or int, optional
        Column name or 0-based index; default the first non-time column.
    fs : float, optional
        Sampling frequency [Hz]; required when the file has no time column.
    """
    path = Path(path)
    reader = READERS.get(path.suffix.lower())
    if reader is None:
        check_exists(path)
        raise InputFileError(
            f"{path}: unknown file type {path.suffix or '(none)'!r}; readable: {', '.join(sorted(READERS))}"
        )
    return reader(path, column=column, fs=fs)
