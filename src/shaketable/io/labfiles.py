"""Readers for lab formats: Universal File Format dataset 58 (pyuff) and LabVIEW ``.lvm``.

The LabVIEW reader lives in :mod:`shaketable.io.lvm` (its layout rules are in that module's
docstring); ``read_lvm`` and ``lvm_channels`` stay importable from here.
"""

from __future__ import annotations

from pathlib import Path

from ..errors import InputFileError
from ._channel import Channel
from ._messages import quote, reason
from ._table import TableEntry, from_channels, fs_from_increment, numeric_1d
from .lvm import lvm_channels, read_lvm

__all__ = ["uff_channels", "read_uff", "lvm_channels", "read_lvm"]


def uff_channels(path: Path) -> dict[str, TableEntry]:
    """Time-series channels (dataset 58) as name -> (data, fs, unit).

    Parameters
    ----------
    path : Path
        The file.

    Returns
    -------
    dict of str to TableEntry
        The channel table, name -> entry.

    Raises
    ------
    InputFileError
        When the file cannot be read as this format.
    """
    import pyuff

    try:
        sets = pyuff.UFF(str(path)).read_sets()
    except Exception as exc:  # pyuff raises several types on malformed files (a narrow catch: one parse call)
        raise InputFileError(f"{path}: not a readable UFF file ({type(exc).__name__}: {reason(exc)})") from None
    if isinstance(sets, dict):
        sets = [sets]
    channels = {}
    for i, s in enumerate(sets):
        if s.get("type") != 58:
            continue
        data = numeric_1d(s.get("data"))
        if data is None:
            continue
        name = str(s.get("id1") or f"dataset {i}").strip() or f"dataset {i}"
        fs = fs_from_increment(s.get("abscissa_inc"), path, f"dataset {quote(name)} abscissa_inc")
        channels[name] = TableEntry(data, fs, str(s.get("ordinate_axis_units_lab", "") or "").strip())
    return channels


def read_uff(path: str | Path, *, column: str | int | None = None, fs: float | None = None) -> Channel:
    """A dataset-58 channel of a UFF file; fs from ``abscissa_inc``, unit from the ordinate label.

    Parameters
    ----------
    path : str or Path
        The file.
    column : str or int, optional
        Channel name (or the unique last part of one) or 0-based index; default the first channel.
    fs : float, optional
        Sampling frequency [Hz]; overrides the file's (required when it gives none).

    Returns
    -------
    Channel
        The channel.

    Raises
    ------
    InputFileError
        When the file cannot be read as this format, or the channel is missing or unusable.
    """
    path = Path(path)
    return from_channels(uff_channels(path), column, fs, path)

