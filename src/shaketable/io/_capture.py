"""What libraries say while they read a file, kept from stderr and turned into one warning of ours.

npTDMS logs through :mod:`logging` (with its own console handler), scipy's wavfile and
loadmat call :func:`warnings.warn`, h5py may too. A reader runs the library inside
:func:`library_messages`, which collects those messages instead of letting them print,
and hands them to :func:`reader_warning` for the Channel's warnings.
"""

from __future__ import annotations

import contextlib
import logging
import threading
import warnings
from collections.abc import Iterable, Iterator

from ..diagnostics import Diagnostic, WarningCode
from ._messages import MAX_REASON, reason


class _Collect(logging.Filter):
    """Keeps the records of one thread (the reading one) and stops them there; other threads' pass."""

    def __init__(self, into: list):
        super().__init__()
        self.into, self.thread = into, threading.get_ident()

    def filter(self, record: logging.LogRecord) -> bool:
        if record.thread != self.thread:
            return True
        if record.levelno >= logging.WARNING:  # the read's debug chatter is dropped, not kept
            self.into.append(record.getMessage())
        return False


@contextlib.contextmanager
def library_messages(*loggers: str) -> Iterator[list[str]]:
    """Collect ``warnings.warn`` calls and the log records of the loggers named ``loggers``, as text.

    The loggers' children too, in order; none reaches a handler or stderr.

    A filter on the logger itself is used, not a handler: a record a logger's filter refuses is
    neither handled there nor passed to its parents (npTDMS puts a console handler on each of
    its module loggers, so stopping it at the root would be too late).
    """
    messages: list[str] = []
    names = [n for n in list(logging.Logger.manager.loggerDict)  # a copy: other threads may add loggers
             if any(n == p or n.startswith(p + ".") for p in loggers)]
    targets = [logging.getLogger(n) for n in names] + [logging.getLogger(p) for p in loggers if p not in names]
    keep = _Collect(messages)
    for logger in targets:
        logger.addFilter(keep)
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            yield messages
    finally:
        for logger in targets:
            logger.removeFilter(keep)
    # warnings come after the log lines of the same read: the order within each kind is kept
    messages.extend(str(w.message) for w in caught)


def reader_warning(library: str, messages: Iterable[object]) -> tuple[Diagnostic, ...]:
    """One READER_WARNING (in a tuple) for what ``library`` said while reading; () if it said nothing."""
    unique = list(dict.fromkeys(reason(Exception(m)) for m in messages if str(m).strip()))
    if not unique:
        return ()
    text = "; ".join(unique)
    if len(text) > 2 * MAX_REASON:
        text = text[: 2 * MAX_REASON - 3] + "..."
    return (Diagnostic(WarningCode.READER_WARNING, f"{library} warned while reading the file: {text}"),)
