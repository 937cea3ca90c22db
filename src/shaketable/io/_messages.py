"""Error-message pieces that come from the file (library messages, names): made one short line."""

from __future__ import annotations

import re

MAX_REASON = 200
_SPACE = re.compile(r"\s+")


def _printable(text: str) -> str:
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


def reason(exc: BaseException) -> str:
    """A library's exception as one line (control characters escaped, at most MAX_REASON characters).

    Library messages often quote the file's bytes (names, headers), which may hold newlines.
    """
    text = _printable(_SPACE.sub(" ", str(exc)).strip()) or type(exc).__name__
    return text if len(text) <= MAX_REASON else text[: MAX_REASON - 3] + "..."


def quote(name: object) -> str:
    """A name read from a file, quoted for a message: 'accel' (escaped if it holds control characters)."""
    text = str(name)
    return f"'{_printable(text)}'" if "'" not in text else repr(text)


def describe(value: object) -> str:
    """A value read from a file (an attribute, a property), as a short one-line repr."""
    text = _printable(_SPACE.sub(" ", repr(value)))
    return text if len(text) <= MAX_REASON else text[: MAX_REASON - 3] + "..."
