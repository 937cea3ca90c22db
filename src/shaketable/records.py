"""Cutting a segment out of a record."""

from __future__ import annotations

import math

from . import _validate
from .errors import InvalidParameterError

__all__ = ["segment"]


def segment(signal, fs, *, start=None, end=None):
    """Samples of ``signal`` from ``start`` to ``end`` seconds after its first sample.

    ``start`` is inclusive and ``end`` exclusive, both rounded to the nearest sample;
    ``None`` means the beginning or the end of the record. Phases estimated from the
    segment refer to its own first sample.
    """
    a = _validate.signal_array(signal)
    fs = _validate.positive_float(fs, "fs", "Hz")
    duration = a.size / fs
    first, last = 0, a.size
    if start is not None:
        start = _seconds(start, "start")
        if start >= duration:
            raise InvalidParameterError(f"start={start:g} s is beyond the record, which lasts {duration:g} s")
        first = int(round(start * fs))
    if end is not None:
        end = _seconds(end, "end")
        last = min(int(round(end * fs)), a.size)
    if last <= first:
        raise InvalidParameterError(
            f"the segment from {first / fs:g} s to {last / fs:g} s is empty; end must be after start "
            f"(the record lasts {duration:g} s)"
        )
    return a[first:last]


def _seconds(value, name: str) -> float:
    if isinstance(value, bool):
        raise InvalidParameterError(f"{name}={value!r} must be a time in seconds >= 0")
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise InvalidParameterError(f"{name}={value!r} must be a time in seconds >= 0") from None
    if not math.isfinite(value) or value < 0:
        raise InvalidParameterError(f"{name}={value:g} s is out of range; it must be finite and >= 0")
    return value
