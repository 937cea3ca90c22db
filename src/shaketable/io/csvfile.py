"""CSV, TSV and text tables (parsed by pandas).

A header row or none (then the columns are named 0, 1, ...); the delimiter (comma,
semicolon, tab or white space) and a decimal comma are detected; lines starting with
``#`` are comments. A column named ``time`` or ``t`` (any case), or the one given as
``time_column``, gives the sampling; otherwise the caller must give ``fs``. The signal
is the named column, a 0-based index, or the first non-time column.
"""

from __future__ import annotations

import io
import math
import re
from pathlib import Path

import numpy as np

from .. import _validate
from ..errors import InputFileError
from ._channel import Channel
from ._messages import quote

TIME_NAMES = ("time", "t")
# Sample times may deviate from the fitted uniform grid by this fraction of the
# sampling interval (rounding of the printed times) before the record counts as
# non-uniform; a dropped or doubled sample deviates by about half a step or more.
UNIFORM_TOLERANCE = 0.05
_NUMBER = re.compile(r"^[+-]?(\d+([.,]\d*)?|[.,]\d+)([eE][+-]?\d+)?$")


def _read_text(path: Path) -> str:
    from . import check_exists

    check_exists(path)
    try:
        return path.read_text(encoding="utf-8-sig")
    except UnicodeDecodeError as exc:
        raise InputFileError(f"{path}: not a text file ({exc.reason} at byte {exc.start})") from None
    except OSError as exc:
        raise InputFileError(f"{path}: cannot be read ({exc.strerror})") from None


def _content(path: Path) -> list[tuple[int, str]]:
    """Non-blank, non-comment lines with their line numbers."""
    text = _read_text(path)
    content = [(i + 1, ln) for i, ln in enumerate(text.splitlines()) if ln.strip() and not ln.lstrip().startswith("#")]
    if not content:
        raise InputFileError(f"{path}: file is empty")
    return content


def _dialect(content) -> tuple[str, str]:
    """(separator, decimal mark) from the first lines."""
    first = content[0][1]
    counts = {d: first.count(d) for d in (";", "\t", ",")}
    sep = max(counts, key=counts.get) if max(counts.values()) else r"\s+"
    decimal = "."
    if sep != ",":
        sample = " ".join(ln for _, ln in content[1:20])
        if re.search(r"\d,\d", sample) and not re.search(r"\d\.\d", sample):
            decimal = ","
    return sep, decimal


def _table(path: Path):
    """(column names, rows as a DataFrame of strings, line number of each row, had_header)."""
    import pandas as pd

    content = _content(path)
    sep, decimal = _dialect(content)
    try:
        frame = pd.read_csv(io.StringIO("\n".join(ln for _, ln in content)), sep=sep, header=None, dtype=str,
                            keep_default_na=False, skipinitialspace=True, engine="c")
    except (pd.errors.ParserError, ValueError, csv_error()) as exc:
        raise InputFileError(f"{path}: not a readable CSV file ({str(exc).splitlines()[0]})") from None
    first = [str(v).strip() for v in frame.iloc[0]]
    has_header = not all(_NUMBER.match(v) for v in first if v)
    if has_header:
        names = first
        frame = frame.iloc[1:]
        lines = [n for n, _ in content[1:]]
    else:
        names = [str(i) for i in range(frame.shape[1])]
        lines = [n for n, _ in content]
    if frame.shape[0] == 0:
        raise InputFileError(f"{path}: no data rows below the header {names}")
    duplicates = sorted({n for n in names if names.count(n) > 1 and n})
    if duplicates:
        raise InputFileError(f"{path}: the header names column(s) {', '.join(map(repr, duplicates))} more than once")
    return names, frame, lines, decimal


def csv_error():
    import csv

    return csv.Error


def header(path) -> list[str]:
    """The column names of a table (0, 1, ... without a header row)."""
    return _table(Path(path))[0]


def has_time(names) -> bool:
    return any(str(n).lower() in TIME_NAMES for n in names)


def _index(names, column, path: Path, what: str) -> int:
    if isinstance(column, str) and column in names:
        return names.index(column)
    try:
        index = int(column)
    except (TypeError, ValueError):
        raise InputFileError(
            f"{path}: no {what} named {column!r}; the columns are {', '.join(map(repr, names))}"
        ) from None
    if not 0 <= index < len(names):
        raise InputFileError(f"{path}: {what} index {index} is out of range; the file has columns 0..{len(names) - 1}")
    return index


def _numeric(frame, index: int, name: str, lines, decimal: str, path: Path) -> np.ndarray:
    cells = frame.iloc[:, index].astype(str).str.strip() if index < frame.shape[1] else None
    if cells is None:
        raise InputFileError(f"{path}: column {quote(name)} has no values")
    text = cells.to_numpy(dtype=str)
    if decimal == ",":
        text = np.char.replace(text, ",", ".")
    if "_" not in "".join(text.tolist()):  # float() accepts 1_0; a data file does not mean it
        try:
            out = text.astype(np.float64)  # the same correctly rounded parse as float()
        except ValueError:
            pass
        else:
            if np.isfinite(out).all():
                return out
    # Something is wrong: find the first bad cell, to name its line.
    out = np.empty(len(cells))
    for r, cell in enumerate(cells):
        text = cell.replace(",", ".") if decimal == "," else cell
        try:
            if "_" in text:  # float() accepts 1_0; a data file does not mean it
                raise ValueError(text)
            out[r] = float(text)
        except ValueError:
            raise InputFileError(f"{path}: column {quote(name)} is not numeric: line {lines[r]} holds {cell!r}") from None
        if not math.isfinite(out[r]):
            raise InputFileError(f"{path}: column {quote(name)} holds {out[r]} at line {lines[r]}; all values must be finite")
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


def list_columns(path) -> list[dict]:
    """The signal columns of a table as ``list_channels`` entries, from one parse of the file (fs from
    the time column, None without one); the error of the last unreadable column if none is readable."""
    path = Path(path)
    names, frame, lines, decimal = _table(path)
    lowered = [n.lower() for n in names]
    time_index = next((lowered.index(n) for n in TIME_NAMES if n in lowered), None)
    file_fs, time_error = None, None
    if time_index is not None:
        try:
            file_fs = fs_from_times(_numeric(frame, time_index, names[time_index], lines, decimal, path), str(path))
        except InputFileError as exc:
            time_error = exc
    out, error = [], None
    for index, name in enumerate(names):
        if lowered[index] in TIME_NAMES:
            continue
        try:
            values = _numeric(frame, index, name, lines, decimal, path)
        except InputFileError as exc:
            error = exc
            continue
        if time_error is not None:
            error = time_error
            continue
        out.append({"name": name, "fs": file_fs, "samples": int(values.size), "unit": ""})
    if not out and error is not None:
        raise error
    return out


def read_csv(path, *, column=None, fs=None, time_column=None) -> Channel:
    """Read one signal column of a table; see the module docstring."""
    path = Path(path)
    names, frame, lines, decimal = _table(path)
    lowered = [n.lower() for n in names]
    if time_column is not None:
        time_index = _index(names, time_column, path, "time column")
    else:
        time_index = next((lowered.index(n) for n in TIME_NAMES if n in lowered), None)
    if column is None:
        index = next((i for i, n in enumerate(lowered) if i != time_index and n not in TIME_NAMES), None)
        if index is None:
            raise InputFileError(f"{path}: no signal column besides the time column(s) {', '.join(map(repr, names))}")
    else:
        index = _index(names, column, path, "column")
    if index == time_index:
        raise InputFileError(f"{path}: column {quote(names[index])} is the time column, not a signal")
    values = _numeric(frame, index, names[index], lines, decimal, path)
    t0 = 0.0
    if time_index is not None:
        times = _numeric(frame, time_index, names[time_index], lines, decimal, path)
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
