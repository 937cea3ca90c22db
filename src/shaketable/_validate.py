"""Argument checks shared by the public functions.

Each check either returns the value in canonical form or raises an error that
names the bad value and the valid range (see ``docs/conventions.md``).
"""

from __future__ import annotations

import math
import numbers
import os
import sys

import numpy as np

from .errors import InvalidParameterError, InvalidSignalError, InvalidTypeError

# Samples larger than this would overflow when squared in eq. (11); no instrument records them.
MAX_ABS_SAMPLE = 1e150
# A regressor larger than this many elements (8 bytes each, 800 MB) is refused where it
# must be built whole (the frequency search); a model costing more than MAX_WORK
# multiply-adds (samples x unknowns^2, some seconds) is refused everywhere.
MAX_REGRESSOR_ELEMENTS = 100_000_000
MAX_WORK = 10_000_000_000


def positive_float(value: object, name: str, unit: str = "") -> float:
    """Return ``value`` as a float that is finite and > 0."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise InvalidTypeError(f"{name}={value!r} is not a number; {name} must be a finite real > 0")
    try:
        value = float(value)
    except OverflowError:
        raise InvalidParameterError(f"{name} is too large to be a float; {name} must be finite and > 0") from None
    if not math.isfinite(value) or value <= 0.0:
        suffix = f" {unit}" if unit else ""
        raise InvalidParameterError(f"{name}={value}{suffix} is out of range; {name} must be finite and > 0")
    return value


def integer(value: object, name: str, *, minimum: int, maximum: int | None = None) -> int:
    """Return ``value`` as an int within ``[minimum, maximum]``."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise InvalidTypeError(f"{name}={value!r} is not an integer")
    value = int(value)
    if value < minimum or (maximum is not None and value > maximum):
        upper = "" if maximum is None else f" and <= {maximum}"
        raise InvalidParameterError(f"{name}={value} is out of range; {name} must be >= {minimum}{upper}")
    return value


def signal_array(signal: object, name: str = "signal") -> np.ndarray:
    """Return ``signal`` as a 1-D float64 array of finite samples."""
    try:
        array = np.asarray(signal)
    except Exception as exc:  # ragged lists and the like
        raise InvalidTypeError(f"{name} cannot be read as an array: {exc}") from None
    if array.dtype == bool or not (np.issubdtype(array.dtype, np.integer) or np.issubdtype(array.dtype, np.floating)):
        raise InvalidTypeError(f"{name} has dtype {array.dtype}; it must hold real numbers")
    if array.ndim != 1:
        raise InvalidSignalError(f"{name} has shape {array.shape}; it must be one-dimensional")
    try:
        array = np.ascontiguousarray(array, dtype=np.float64)
    except OverflowError:
        raise InvalidSignalError(f"{name} holds integers too large for a float") from None
    if not array.size:
        return array
    # One reduction and no temporary: every |a_k| <= sqrt(a'a), which is NaN or infinite when a sample is; only
    # when it is not below MAX_ABS_SAMPLE are min and max looked at.
    with np.errstate(over="ignore", invalid="ignore"):
        energy = float(array @ array)
    if energy <= MAX_ABS_SAMPLE**2:
        return array
    hi, lo = float(array.max()), float(array.min())
    if not (math.isfinite(hi) and math.isfinite(lo)):
        finite = np.isfinite(array)
        k = int(np.flatnonzero(~finite)[0])
        raise InvalidSignalError(
            f"{name} holds {array[k]} at sample {k} ({int((~finite).sum())} non-finite samples); all samples must "
            "be finite"
        )
    if max(hi, -lo) > MAX_ABS_SAMPLE:
        k = int(np.argmax(np.abs(array)))
        raise InvalidSignalError(
            f"{name} holds {array[k]:g} at sample {k}; samples must stay within +-{MAX_ABS_SAMPLE:g} "
            "(their squares must not overflow)"
        )
    return array


def work(n_samples: int, unknowns: int, *, moments: bool = False) -> None:
    """Refuse a model whose normal equations would take minutes to build.

    Samples x unknowns^2 multiply-adds
    for the whole regressor, samples x 2 unknowns for block moments (``moments``, :mod:`shaketable.blocksums`).
    """
    cost, how = (n_samples * 2 * unknowns, "2 unknowns") if moments else (n_samples * unknowns**2, "unknowns^2")
    if cost > MAX_WORK:
        raise InvalidParameterError(
            f"{n_samples} samples x {how} = {cost:.3g} operations exceeds the "
            f"limit of {MAX_WORK:.0e}; use fewer harmonics or a shorter segment (--start/--end)"
        )


def regressor_size(n_samples: int, unknowns: int) -> None:
    """Refuse a model whose regressor would not fit the memory budget."""
    if n_samples * unknowns > MAX_REGRESSOR_ELEMENTS:
        raise InvalidParameterError(
            f"{n_samples} samples x {unknowns} unknowns = {n_samples * unknowns:.3g} regressor elements exceeds the "
            f"limit of {MAX_REGRESSOR_ELEMENTS:.0e}; use fewer harmonics or a shorter segment (--start/--end)"
        )


def signal_length(n_samples: int, unknowns: int) -> None:
    """Raise if a record has fewer samples than the model has unknowns."""
    if n_samples < unknowns:
        raise InvalidSignalError(
            f"signal has {n_samples} samples but the model has {unknowns} unknowns; "
            f"at least {unknowns} samples are needed"
        )


def seed_value(seed: object) -> int:
    """Turn a user seed into the non-negative 64-bit integer the kernels use.

    ``None`` draws fresh entropy; an int is used as it is; a
    ``numpy.random.Generator`` gives one draw.
    """
    if seed is None:  # 128 bits of the OS's entropy, as numpy.random.SeedSequence() draws (without importing it)
        return int.from_bytes(os.urandom(16), "little") % (1 << 63)
    random = sys.modules.get("numpy.random")  # a Generator exists only once numpy.random is imported
    if random is not None and isinstance(seed, random.Generator):
        return int(seed.integers(0, 1 << 63))
    if isinstance(seed, bool) or not isinstance(seed, numbers.Integral):
        raise InvalidTypeError(f"seed={seed!r} is not valid; use None, an integer >= 0 or a numpy Generator")
    seed = int(seed)
    if not 0 <= seed < (1 << 64):
        raise InvalidParameterError(f"seed={seed} is out of range; it must be in [0, 2**64)")
    return seed
