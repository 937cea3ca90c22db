"""Records as they come from a file: cutting a segment, and refusing what cannot be analysed."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from . import _validate
from .diagnostics import Diagnostic, WarningCode
from .errors import InvalidParameterError, InvalidSignalError

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

__all__ = ["segment", "check_record", "clipping", "clipping_from_counts"]

# A record counts as clipped when this fraction of its samples sits exactly at its maximum or
# its minimum. A sine sampled by a 16-bit converter spends about 0.25 % of its samples within
# one step of each peak, a 12-bit one about 1 %; an accelerometer or A/D converter at its
# range flattens every peak, typically 5 % to 40 % of the samples.
CLIP_FRACTION = 0.02
MIN_CLIP_SAMPLES = 5


def clipping(signal: ArrayLike) -> tuple[int, float, float] | None:
    """``(samples, fraction, value)`` of the flattened extreme when ``signal`` looks clipped, else None.

    Parameters
    ----------
    signal : array_like
        The record.

    Returns
    -------
    (int, float, float) or None
        The samples sitting exactly at the extreme, their fraction of the record and the extreme's value,
        when they are at least ``MIN_CLIP_SAMPLES`` and ``CLIP_FRACTION`` of the record; else None.

    Raises
    ------
    InvalidTypeError, InvalidSignalError
        If ``signal`` is not a one-dimensional array of finite real samples.
    """
    a = _validate.signal_array(signal)
    if a.size < 2 * MIN_CLIP_SAMPLES:
        return None
    lo, hi = float(a.min()), float(a.max())
    if lo == hi:
        return None
    return clipping_from_counts(a.size, lo, hi, int(np.count_nonzero(a == lo)), int(np.count_nonzero(a == hi)))


def clipping_from_counts(n: int, lo: float, hi: float, at_lo: int, at_hi: int) -> tuple[int, float, float] | None:
    """:func:`clipping`'s rule from a record's extremes and the samples at each.

    :func:`clipping`'s rule from a record's extremes and how many of its ``n`` samples sit at each (a record
    read a chunk at a time counts them chunk by chunk).

    Parameters
    ----------
    n : int
        Samples of the record.
    lo, hi : float
        Its minimum and maximum.
    at_lo, at_hi : int
        Samples exactly at each.

    Returns
    -------
    (int, float, float) or None
        As :func:`clipping` returns it.
    """
    if n < 2 * MIN_CLIP_SAMPLES or lo == hi:
        return None
    count, value = max(((at_hi, hi), (at_lo, lo)), key=lambda c: c[0])
    if count >= MIN_CLIP_SAMPLES and count >= CLIP_FRACTION * n:
        return count, count / n, value
    return None


def check_record(signal: ArrayLike, *, allow_clipped: bool = False) -> tuple[Diagnostic, ...]:
    """Refuse a record with nothing to analyse (constant) or, unless allowed, a clipped one.

    A clipped record's harmonics are mostly those of the clipping (sensor or converter at its
    range), not the table's; ``allow_clipped=True`` analyses it anyway, and the CLIPPED warning
    returned (a tuple of :class:`~shaketable.diagnostics.Diagnostic`, empty otherwise) says so.

    Parameters
    ----------
    signal : array_like
        The record.
    allow_clipped : bool, optional
        Analyse a clipped record anyway.

    Returns
    -------
    tuple of Diagnostic
        The CLIPPED warning for a clipped record allowed, else empty.

    Raises
    ------
    InvalidSignalError
        If the record is constant, or clipped and not allowed.
    """
    a = _validate.signal_array(signal)
    if a.size and float(a.min()) == float(a.max()):
        raise InvalidSignalError(f"the record is constant (every sample is {a[0]:g}): it holds no harmonics to "
                                 "estimate")
    return clipped_outcome(clipping(a), allow_clipped=allow_clipped)


def clipped_outcome(clipped: tuple[int, float, float] | None, *, allow_clipped: bool) -> tuple[Diagnostic, ...]:
    """What :func:`check_record` does with :func:`clipping`'s finding.

    Nothing, the CLIPPED warning (allowed), or refuse the record.

    Parameters
    ----------
    clipped : (int, float, float) or None
        What :func:`clipping` (or :func:`clipping_from_counts`) found.
    allow_clipped : bool
        Analyse a clipped record anyway.

    Returns
    -------
    tuple of Diagnostic
        The CLIPPED warning for a clipped record allowed, else empty.

    Raises
    ------
    InvalidSignalError
        If the record is clipped and not allowed.
    """
    if clipped is not None and allow_clipped:
        count, fraction, value = clipped
        return (Diagnostic(WarningCode.CLIPPED, f"the record looks clipped ({count} samples, {100 * fraction:.1f} %, "
                           f"sit exactly at {value:g}), analysed as asked: its harmonics include the clipping's"),)
    if clipped is not None:
        count, fraction, value = clipped
        raise InvalidSignalError(
            f"the record looks clipped: {count} samples ({100 * fraction:.1f} %) sit exactly at {value:g} "
            f"(more than {100 * CLIP_FRACTION:g} %: a sensor or converter at its range adds harmonics of its own); "
            "allow it explicitly (allow_clipped=True, --allow-clipped) to analyse it anyway"
        )
    return ()


def segment(signal: ArrayLike, fs: float, *, start: float | None = None, end: float | None = None) -> np.ndarray:
    """Samples of ``signal`` from ``start`` to ``end`` seconds after its first sample.

    ``start`` is inclusive and ``end`` exclusive, both rounded to the nearest sample;
    ``None`` means the beginning or the end of the record. Phases estimated from the
    segment refer to its own first sample.

    Parameters
    ----------
    signal : array_like
        The record.
    fs : float
        Sampling frequency [Hz].
    start, end : float, optional
        Seconds after the first sample (default: the beginning, the end).

    Returns
    -------
    numpy.ndarray
        The segment's samples (a view of the record as float64).

    Raises
    ------
    InvalidParameterError
        If ``start`` or ``end`` is not a time >= 0, ``start`` is beyond the record or the segment is empty.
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


def _seconds(value: Any, name: str) -> float:
    if isinstance(value, bool):
        raise InvalidParameterError(f"{name}={value!r} must be a time in seconds >= 0")
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise InvalidParameterError(f"{name}={value!r} must be a time in seconds >= 0") from None
    if not math.isfinite(value) or value < 0:
        raise InvalidParameterError(f"{name}={value:g} s is out of range; it must be finite and >= 0")
    return value
