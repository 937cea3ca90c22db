"""CSV reader: a header row, then one sample per row.

A column named ``time`` or ``t`` (any case) gives the sampling; otherwise the
caller must give ``fs``. The signal is the named column, or the first
non-time column.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

from .. import _validate
from ..errors import InputFileError
from ._channel import Channel

TIME_NAMES = ("time", "t")
# Sample times may deviate from the fitted uniform grid by this fraction of the
# sampling interval (rounding of the printed times) before the record counts as
# non-uniform; a dropped or doubled sample deviates by about half a step or more.
UNIFORM_TOLERANCE = 0.05


def _sniff_delimiter(header: str) -> str:
    counts = {d: header.count(d) for d in (",", ";", "\t")}
    best = max(counts, key=counts.get)
    return best if counts[best] else ","


def _column_index(names: list[str], column, path: Path, time_index: int | None) -> int:
    if column is None:
        for i, name in enumerate(names):
            if i != time_index and name.lower() not in TIME_NAMES:
                return i
        raise InputFileError(f"{path}: no signal column besides the time column(s) {', '.join(map(repr, names))}")
    if isinstance(column, str) and column in names:
        return names.index(column)
    try:
        index = int(column)
    except (TypeError, ValueError):
        raise InputFileError(
            f"{path}: no column named {column!r}; the columns are {', '.join(map(repr, names))}"
        ) from None
    if not 0 <= index < len(names):
        raise InputFileError(f"{path}: column index {index} is out of range; the file has columns 0..{len(names) - 1}")
    return index


def _numeric(rows: list[tuple[int, list[str]]], index: int, name: str, path: Path) -> np.ndarray:
    """One column as floats; ``rows`` pairs each row with its line number in the file."""
    out = np.empty(len(rows))
    for r, (line, row) in enumerate(rows):
        cell = row[index].strip() if index < len(row) else ""
        try:
            if "_" in cell:  # float() accepts 1_0; a data file does not mean it
                raise ValueError(cell)
            out[r] = float(cell)
        except ValueError:
            raise InputFileError(f"{path}: column '{name}' is not numeric: line {line} holds {cell!r}") from None
        if not math.isfinite(out[r]):
            raise InputFileError(f"{path}: column '{name}' holds {out[r]} at line {line}; all values must be finite")
    return out


def fs_from_times(times: np.ndarray, source: str) -> float:
    """Sampling frequency from sample times, checking that they are uniform."""
    if times.size < 2:
        raise InputFileError(f"{source}: a time column needs at least 2 samples to give the sampling")
    if not np.all(np.diff(times) > 0):
        k = int(np.flatnonzero(np.diff(times) <= 0)[0]) + 1
        raise InputFileError(f"{source}: time does not increase at sample {k} ({times[k - 1]} s, then {times[k]} s)")
    # Least-squares grid t_k = t_0 + k dt: robust to the rounding of printed times.
    k = np.arange(times.size) - (times.size - 1) / 2.0
    dt = float(k @ (times - times.mean()) / (k @ k))
    deviation = np.abs(times - (times.mean() + dt * k))
    worst = int(np.argmax(deviation))
    if deviation[worst] > UNIFORM_TOLERANCE * dt:
        raise InputFileError(
            f"{source}: time column is not uniformly spaced: sample {worst} at {times[worst]} s is "
            f"{deviation[worst]:.3g} s off the grid of {dt:.6g} s (tolerance {UNIFORM_TOLERANCE:g} of a step)"
        )
    return 1.0 / dt


def header(path) -> list[str]:
    """The column names of a CSV file."""
    path = Path(path)
    text = _read_text(path)
    lines = text.splitlines()
    if not lines or not text.strip():
        raise InputFileError(f"{path}: file is empty")
    return [n.strip() for n in next(csv.reader(lines[:1], delimiter=_sniff_delimiter(lines[0])))]


def has_time(names) -> bool:
    return any(n.lower() in TIME_NAMES for n in names)


def read_csv(path, *, column=None, fs=None) -> Channel:
    """Read one signal column of a CSV file; see the module docstring."""
    path = Path(path)
    text = _read_text(path)
    lines = text.splitlines()
    if not lines or not text.strip():
        raise InputFileError(f"{path}: file is empty")
    reader = csv.reader(lines, delimiter=_sniff_delimiter(lines[0]))
    try:
        names = [n.strip() for n in next(reader)]
        rows = [(line, row) for line, row in enumerate(reader, start=2) if any(cell.strip() for cell in row)]
    except csv.Error as exc:
        raise InputFileError(f"{path}: not a readable CSV file ({exc})") from None
    if not rows:
        raise InputFileError(f"{path}: no data rows below the header {names}")
    duplicates = sorted({n for n in names if names.count(n) > 1 and n})
    if duplicates:
        raise InputFileError(f"{path}: the header names column(s) {', '.join(map(repr, duplicates))} more than once")
    lowered = [n.lower() for n in names]
    time_index = next((lowered.index(n) for n in TIME_NAMES if n in lowered), None)
    index = _column_index(names, column, path, time_index)
    if index == time_index:
        raise InputFileError(f"{path}: column '{names[index]}' is the time column, not a signal")
    values = _numeric(rows, index, names[index], path)
    t0 = 0.0
    if time_index is not None:
        times = _numeric(rows, time_index, names[time_index], path)
        file_fs = fs_from_times(times, str(path))
        t0 = float(times[0])
        if fs is not None:
            fs = _validate.positive_float(fs, "fs", "Hz")
            if not math.isclose(fs, file_fs, rel_tol=1e-6):
                raise InputFileError(f"{path}: --fs {fs:g} Hz disagrees with the time column ({file_fs:.6g} Hz)")
        fs = file_fs
    elif fs is None:
        raise InputFileError(f"{path}: no 'time' or 't' column; give the sampling frequency (fs)")
    else:
        fs = _validate.positive_float(fs, "fs", "Hz")
    return Channel(values=values, fs=fs, name=names[index], t0=t0, source=str(path))


def _read_text(path: Path) -> str:
    from . import check_exists

    check_exists(path)
    try:
        return path.read_text(encoding="utf-8-sig")
    except UnicodeDecodeError as exc:
        raise InputFileError(f"{path}: not a text CSV file ({exc.reason} at byte {exc.start})") from None
    except OSError as exc:
        raise InputFileError(f"{path}: cannot be read ({exc.strerror})") from None
