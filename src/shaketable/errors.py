"""Exception types raised by shaketable.

Every error a user can cause is a subclass of a builtin (``ValueError`` or
``TypeError``), so ``except ValueError`` keeps working, and of
:class:`ShaketableError`, so the CLI can tell a user's mistake from a bug.
"""

from __future__ import annotations

__all__ = [
    "ShaketableError",
    "InvalidParameterError",
    "InvalidSignalError",
    "InvalidTypeError",
    "InputFileError",
    "MissingFileError",
]


class ShaketableError(Exception):
    """Base class of the errors a caller can cause."""


class InvalidParameterError(ShaketableError, ValueError):
    """A parameter (f0, fs, harmonics, method, ...) is outside its valid range."""


class InvalidSignalError(ShaketableError, ValueError):
    """The signal cannot be analysed (NaN/Inf, wrong shape, too short, ...)."""


class InvalidTypeError(ShaketableError, TypeError):
    """An argument has the wrong type."""


class InputFileError(ShaketableError, ValueError):
    """An input file cannot be read as a signal."""


class MissingFileError(InputFileError, FileNotFoundError):
    """An input file does not exist."""
