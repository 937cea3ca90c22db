"""Channel tables: what the container and lab-format readers share.

Each format has one ``*_channels(path)`` function giving every channel as name ->
:class:`TableEntry` (samples, fs or None, unit, warnings, t0); :func:`from_channels` picks one
(by name, by the unique last part of a name such as ``acc`` for ``group/acc`` or ``rec.acc``,
or by 0-based index; default the first) and makes the :class:`Channel`, and ``list_channels``
lists the same table.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from .. import _validate
from ..diagnostics import Diagnostic, WarningCode
from ..errors import InputFileError
from ._channel import Channel
from ._messages import describe, quote


class TableEntry(NamedTuple):
    """One channel of a file's channel table.

    Attributes
    ----------
    values : numpy.ndarray
        The samples (may be empty: a file cut short took them all).
    fs : float or str or None
        The sampling frequency the file gives [Hz] (None when it gives none).
    unit : str or bytes
        The unit as the file gives it ("" when it gives none).
    warnings : tuple of Diagnostic
        What the reader found about this channel.
    t0 : float
        The time of its first sample [s] (0 when the file gives none).
    """

    values: np.ndarray
    fs: Any
    unit: Any
    warnings: tuple[Diagnostic, ...] = ()
    t0: float = 0.0


def pick(channels: Mapping[str, object], column: str | int | float | None, path: Path) -> str:
    """The name of the chosen channel among ``channels`` (name -> array).

    The exact name, a 0-based index, or the unique channel whose name ends in ``/column`` or ``.column`` (a TDMS or HDF5
    path ``group/acc``, a MATLAB struct field ``rec.acc``).
    """
    names = list(channels)
    if not names:
        raise InputFileError(f"{path}: no numeric channel in the file")
    if column is None:  # the first that holds samples (a file cut short may list one that lost them all)
        return next((n for n in names if holds_samples(channels[n])), names[0])
    if str(column) in channels:
        return str(column)
    if isinstance(column, float) and not column.is_integer():
        raise InputFileError(f"{path}: channel index {column!r} is not a whole number")
    try:
        index = int(column)
    except (TypeError, ValueError):
        parts = last_part_matches(names, str(column))
        found = parts or variants(names, str(column))
        if len(found) == 1:
            return found[0]
        if found:
            how = "it is the last part of" if parts else "the file holds"
            raise InputFileError(f"{path}: channel {column!r} is ambiguous: {how} "
                                 f"{', '.join(map(quote, found))}; give the full name") from None
        raise InputFileError(f"{path}: no channel named {column!r}; the channels are "
                             f"{', '.join(map(repr, names))}") from None
    if not 0 <= index < len(names):
        raise InputFileError(f"{path}: channel index {index} is out of range; the file has channels "
                             f"0..{len(names) - 1}")
    return names[index]


def holds_samples(entry: Any) -> bool:
    """Whether a channel-table entry (or an object with ``values``) holds any sample."""
    return np.size(entry.values if isinstance(entry, TableEntry) else getattr(entry, "values", entry)) > 0


def variants(names: Iterable[str], column: str) -> list[str]:
    """The names that are ``column`` qualified by a reader: ``acc (segment 2)``, ``acc (column 3)``."""
    return [n for n in names if n.startswith(column + " (") and n.endswith(")")] if column else []


def last_part_matches(names: Iterable[str], column: str) -> list[str]:
    """The names that end in ``column`` after a path separator (``/`` or ``.``)."""
    return [n for n in names if n.endswith("/" + column) or n.endswith("." + column)] if column else []


def numeric_1d(value: object) -> np.ndarray | None:
    array = np.asarray(value)
    if array.dtype.kind not in "fiu" or array.size < 2:
        return None
    array = np.squeeze(array)
    return array.astype(np.float64) if array.ndim == 1 else None


def matrix_columns(name: str, value: object) -> list[tuple[str, np.ndarray]]:
    """The channels one stored array holds.

    Itself if 1-D, its columns ``name[j]`` if a 2-D matrix (the longer axis being time), nothing otherwise.
    """
    one = numeric_1d(value)
    if one is not None:
        return [(name, one)]
    array = np.squeeze(np.asarray(value))
    if array.dtype.kind not in "fiu" or array.ndim != 2 or min(array.shape) > MAX_MATRIX_CHANNELS:
        return []
    if array.shape[0] < array.shape[1]:
        array = array.T
    return [(f"{name}[{j}]", array[:, j].astype(np.float64)) for j in range(array.shape[1])]


# A 2-D array with more columns than this is not taken for channels side by side.
MAX_MATRIX_CHANNELS = 64


def stored_number(value: Any) -> float:
    """A number stored in a file (a scalar, a 1-element array, a numeric string), or NaN."""
    try:
        return float(np.asarray(value).ravel()[0]) if np.size(value) == 1 else math.nan
    except (TypeError, ValueError, OverflowError):
        return math.nan


def stored_fs(value: object, path: Path, where: str) -> float | None:
    """A sampling frequency stored in a file, as a float (None if absent)."""
    if value is None:
        return None
    fs = stored_number(value)
    if not (math.isfinite(fs) and fs > 0):
        raise InputFileError(f"{path}: {where} fs={describe(value)} is not a sampling frequency (a number > 0)")
    return fs


def fs_from_increment(value: object, path: Path, where: str) -> float | None:
    """The sampling frequency 1 / a stored sample interval (None if absent or 0)."""
    if value is None or (isinstance(value, str) and not value.strip()):
        return None
    increment = stored_number(value)
    if increment == 0:
        return None
    with np.errstate(divide="ignore", over="ignore"):
        fs = 1.0 / increment if increment > 0 else math.nan
    if not (math.isfinite(fs) and fs > 0):
        raise InputFileError(f"{path}: {where} {describe(value)} is not a sample interval (a number > 0 whose "
                             "inverse is finite)")
    return fs


def from_channels(channels: dict[str, TableEntry], column: str | int | None, fs: float | None, path: Path) -> Channel:
    """The chosen channel of a channel table; a given ``fs`` overrides the file's.

    Parameters
    ----------
    channels : dict of str to TableEntry
        The file's channel table.
    column : str or int, optional
        A name, a unique last part of a name, or a 0-based index; default the first channel holding samples.
    fs : float, optional
        Sampling frequency [Hz] that overrides the file's.
    path : Path
        The file (for messages).

    Returns
    -------
    Channel
        The channel, with the entry's warnings and ``t0``.

    Raises
    ------
    InputFileError
        When no channel matches, or the chosen one holds no samples, no sampling or a non-finite sample.
    """
    name = pick(channels, column, path)
    return table_channel(channels[name], name, fs, path)


def table_channel(entry: TableEntry, name: str, fs: float | None, path: Path) -> Channel:
    """The Channel of one table entry; a given ``fs`` overrides the file's.

    Parameters
    ----------
    entry : TableEntry
        The channel's entry.
    name : str
        Its name.
    fs : float, optional
        Sampling frequency [Hz] that overrides the file's.
    path : Path
        The file (for messages).

    Returns
    -------
    Channel
        The channel.

    Raises
    ------
    InputFileError
        When it holds no samples, no sampling or a non-finite sample.
    """
    return make_channel(entry.values, fs if fs is not None else entry.fs, name, path, entry.unit,
                        warnings=entry.warnings, t0=float(entry.t0))


def make_channel(array: np.ndarray, fs: float | str | None, name: str, path: Path, unit: str | bytes = "", *,
                 warnings: tuple[Diagnostic, ...] = (), t0: float = 0.0) -> Channel:
    if np.size(array) == 0:
        cut = next((w.message for w in warnings if w.code == WarningCode.TRUNCATED), "")
        raise InputFileError(f"{path}: channel {quote(name)} holds no samples" + (f" ({cut})" if cut else ""))
    if fs is None:
        raise InputFileError(f"{path}: channel {quote(name)} carries no sampling; give the sampling frequency (fs)")
    rate = (_validate.positive_float(fs, "fs", "Hz") if not isinstance(fs, str)
            else stored_fs(fs, path, f"channel {quote(name)}"))
    assert rate is not None  # stored_fs gives None only for an absent value, and fs is a string here
    if isinstance(unit, bytes):
        unit = unit.decode("utf-8", "replace")
    if not np.isfinite(array).all():
        k = int(np.flatnonzero(~np.isfinite(array))[0])
        raise InputFileError(f"{path}: channel {quote(name)} holds {array[k]} at sample {k}; "
                             "all samples must be finite")
    if not math.isfinite(t0):
        t0 = 0.0  # a time base of huge values: its first time is no time
    return Channel(values=array, fs=rate, name=name, t0=t0, source=str(path), unit_str=str(unit), warnings=warnings)


