"""CSV, TSV and text tables, as DAQ software writes them.

A table of at most ``SPLIT_LINES`` lines without quotes, every row as wide as the first, is
split here (importing pandas would cost more than reading it); any other is parsed by pandas'
C engine, which reads such a table into the very same cells.

Text
    UTF-8 with or without a byte-order mark, UTF-16 with one (LE or BE), and Windows-1252
    (which covers Latin-1 text) as European-locale DAQs and controllers write it. Detection:
    the byte-order mark first, then strict UTF-8, then Windows-1252; a NUL byte or a byte
    Windows-1252 does not define is refused, naming it, and so is a number cell that holds
    a byte only the Windows-1252 reading made a character of.
Layout
    Lines starting with ``#`` are comments; blank lines are skipped. A preamble of metadata
    above the table (``Date: ...``, ``Sample rate: 1000 Hz``, ``Operator;Smith``, a title) is
    found automatically (the table starts at its first block of numbers; the line above it
    is the header when it has as many cells, with an optional line of units in between:
    ``s,m/s^2`` or ``[s];[g]``); ``skip_rows=N`` instead makes the table start after the
    first N lines of the file. A table may have no header; its columns are then named 0, 1, ...
    The separator (comma, semicolon, tab or white space) and a decimal comma are detected.
Columns
    A header cell is a name and a unit: ``Accel (g)``, ``acc [m/s^2]``, ``t/s`` (the unit may
    come from the units line instead). A channel is named by its bare name (``Accel``) and
    carries its unit as written (``Channel.unit_str``). ``column`` and ``time_column`` match
    the whole cell (``Accel (g)``), the bare name (``Accel``) or a 0-based index.
Sampling
    A column named ``time`` or ``t`` (any case, any unit), or the one ``time_column`` names,
    gives the sampling: its unit (s, ms, us, µs, ns, min or h; seconds when it has none) is
    converted to seconds, so ``fs`` and ``t0`` are right; its times must be uniform. Without
    one, ``fs`` is the caller's, or else the rate a preamble line states (``Sample rate:
    1000 Hz``, ``fs=2000``, ``Sampling Frequency;500``); a stated rate that disagrees with the
    time column by more than 0.1 % gives a TIME_STEP_MISMATCH warning (the time column wins).
"""

from __future__ import annotations

import io
import math
import re
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .. import _validate
from ..diagnostics import Diagnostic, WarningCode
from ..errors import InputFileError
from . import _tabletext as tabletext
from ._channel import Channel
from ._files import check_exists
from ._messages import quote

TIME_NAMES = ("time", "t")
# Sample times may deviate from the fitted uniform grid by this fraction of the
# sampling interval (rounding of the printed times) before the record counts as
# non-uniform; a dropped or doubled sample deviates by about half a step or more.
UNIFORM_TOLERANCE = 0.05
# A preamble's sampling rate and the time column's may differ by this fraction (a rate
# printed with 3-4 digits, times rounded to the printed step) before it is worth a warning.
RATE_TOLERANCE = 1e-3
# The patterns below are compiled where first used (re keeps them): most tables need only the first, and
# compiling all three at import cost every fresh CLI run (docs/benchmarks.md).
_NUMBER = r"^[+-]?(\d+([.,]\d*)?|[.,]\d+)([eE][+-]?\d+)?$"
# Tables up to this many lines are split without pandas (below, ``_split``).
SPLIT_LINES = 100_000
# A row of a white-space table the plain split reads as pandas does: numbers apart by spaces and tabs
# (pandas' C engine splits there and nowhere else; str.split would split at any Unicode space too).
_WHITE_NUMBERS = r"[ \t]*[0-9.,eE+-]+(?:[ \t]+[0-9.,eE+-]+)*[ \t]*"
# A number written with '.' grouping thousands and a decimal comma, as European locales print it.
_GROUPED = r"[+-]?\d{1,3}(?:\.\d{3})+(?:,\d*)?(?:[eE][+-]?\d+)?"


@dataclass
class _Table:
    """A parsed table: one entry per column in ``cells``, ``names`` and ``units``."""

    cells: list  # header cells as written ("Accel (g)"); "0", "1", ... without a header
    names: list  # bare names ("Accel")
    units: list  # units as written ("g"; "" when the file gives none)
    frame: _Cells | _Frame  # the data rows, as strings
    lines: list  # the file's line number of each data row
    decimal: str
    encoding: str
    rate: tuple | None  # (Hz, the line) when the preamble states a sampling rate
    thousands: bool = False  # '.' groups thousands (1.234,5) in a decimal-comma table


def _read_text(path: Path) -> tuple[str, str]:
    check_exists(path)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise InputFileError(f"{path}: cannot be read ({exc.strerror})") from None
    return tabletext.decode(raw, str(path))


def _table(path: Path, skip_rows: int | None = None) -> _Table:
    """Decode, find the table (module docstring), parse its rows with pandas."""
    decoded, encoding = _read_text(path)
    every_line = decoded.splitlines()
    content = [(i + 1, ln) for i, ln in enumerate(every_line) if ln.strip() and not ln.lstrip().startswith("#")]
    if not content:
        raise InputFileError(f"{path}: file is empty")
    start, has_header = _locate(content, skip_rows, path)
    rows = content[start:]  # (line number, text) from the header (or first data row) on
    head = rows[0][1] if has_header or (has_header is None and not tabletext.numeric_line(rows[0][1])) else None
    sep, decimal, thousands = _dialect(rows, head)
    frame = _parse(rows, sep, head is not None, path)
    lines = [n for n, _ in rows]
    header_cells = [str(v).strip() for v in frame.first()]
    if has_header is None:
        number = re.compile(_NUMBER)
        has_header = not all(number.match(v) for v in header_cells if v)
    row_units = None
    if has_header:
        frame, lines = frame.rest(), lines[1:]
        below = [v if isinstance(v, str) else "" for v in frame.first()] if frame.rows else []
        if tabletext.is_units_row(below):
            row_units = [tabletext.unit_cell(v) or "" for v in below]
            frame, lines = frame.rest(), lines[1:]
        cells = header_cells
    else:
        cells = [str(i) for i in range(frame.columns)]
    if frame.rows == 0:
        raise InputFileError(f"{path}: no data rows below the header {cells}")
    duplicates = sorted({n for n in cells if cells.count(n) > 1 and n})
    if duplicates:
        raise InputFileError(f"{path}: the header names column(s) {', '.join(map(repr, duplicates))} more than once")
    split = [tabletext.split_cell(c) if has_header else (c, "") for c in cells]
    names = [name for name, _ in split]
    units = [unit or (row_units[i] if row_units else "") for i, (_, unit) in enumerate(split)]
    rate = tabletext.preamble_rate(every_line[: rows[0][0] - 1])  # comment lines above the table count too
    return _Table(cells, names, units, frame, lines, decimal, encoding, rate, thousands)


def _locate(content: list[tuple[int, str]], skip_rows: int | None, path: Path) -> tuple[int, bool | None]:
    """(index in ``content`` of the table's first line, whether it is a header; None: decide from its cells)."""
    if skip_rows is None:
        return tabletext.find_table([ln for _, ln in content[: tabletext.SCAN_LINES + 1]])
    skip = _validate.integer(skip_rows, "skip_rows", minimum=0)
    start = next((k for k, (n, _) in enumerate(content) if n > skip), None)
    if start is None:
        raise InputFileError(f"{path}: nothing left to read after skipping {skip} lines (skip_rows)")
    return start, None


def _dialect(rows: list[tuple[int, str]], head: str | None) -> tuple[str, str, bool]:
    """(separator, decimal mark, whether '.' groups thousands) of a table.

    From the header line (None without one) and the first data rows.
    """
    data = rows[1:] if head is not None else rows
    # the first line of numbers (below a units row, if any) speaks for the data
    data_line = next((ln for _, ln in data[:2] if tabletext.numeric_line(ln)), data[0][1] if data else rows[0][1])
    sep = tabletext.separator(head, data_line)
    decimal, thousands = ".", False
    if sep != ",":
        sample = [c.strip().strip('"') for _, ln in data[:200] for c in tabletext.cells(ln, sep)]
        commas = any(re.fullmatch(r"[+-]?\d*,\d+(?:[eE][+-]?\d+)?", c) for c in sample)
        dotted = [c for c in sample if re.search(r"\d\.\d", c)]
        if commas and not dotted:
            decimal = ","
        elif commas and all(re.fullmatch(_GROUPED, c) for c in dotted):
            decimal, thousands = ",", True  # 1.000,105: every '.' groups thousands
    return sep, decimal, thousands


class _Cells:
    """The rows of a table split here, as lists of cells (what ``_Frame`` gives for a DataFrame)."""

    def __init__(self, rows: list, columns: int):
        self._rows, self.rows, self.columns = rows, len(rows), columns

    def first(self) -> list:
        return self._rows[0]

    def rest(self) -> "_Cells":
        return _Cells(self._rows[1:], self.columns)

    def column(self, index: int) -> list:
        return [row[index].strip() for row in self._rows]


class _Frame:
    """The rows of a table pandas parsed (a DataFrame of strings)."""

    def __init__(self, frame: Any) -> None:
        self._frame, (self.rows, self.columns) = frame, frame.shape

    def first(self) -> list:
        return list(self._frame.iloc[0])

    def rest(self) -> "_Frame":
        return _Frame(self._frame.iloc[1:])

    def column(self, index: int) -> list:
        return self._frame.iloc[:, index].astype(str).str.strip().tolist()


def _split(rows: list[tuple[int, str]], sep: str, has_head: bool) -> _Cells | None:
    """The table's lines split into cells, as pandas' C engine splits them, or None.

    None when this cannot be sure to split them so (a quote anywhere, a row of another width than
    the first, a white-space table's row that is not numbers apart by spaces and tabs, more than
    ``SPLIT_LINES`` lines): pandas reads those.
    """
    if len(rows) > SPLIT_LINES:
        return None
    texts = [ln for _, ln in rows]
    if any('"' in ln for ln in texts):
        return None
    if sep == tabletext.WHITESPACE:
        # pandas reads the header's cells as tabletext.cells gives them (header_line_for_pandas quotes each)
        first = tabletext.cells(texts[0], sep) if has_head else None
        body = texts[1:] if has_head else texts
        white = re.compile(_WHITE_NUMBERS)
        if not all(white.fullmatch(ln) for ln in body):
            return None
        table = [ln.split() for ln in body]
        if first is not None:
            table.insert(0, first)
    else:
        table = [ln.split(sep) for ln in texts]
    width = len(table[0])
    if any(len(row) != width for row in table):
        return None
    return _Cells(table, width)


def _parse(rows: list[tuple[int, str]], sep: str, has_head: bool, path: Path) -> _Cells | _Frame:
    """The table's lines as rows of strings.

    Split here when ``_split`` can, else by pandas' C engine (fast on a million rows).
    """
    cells = _split(rows, sep, has_head)
    if cells is not None:
        return cells
    import pandas as pd

    first = rows[0][1]
    if has_head and sep == tabletext.WHITESPACE:
        first = tabletext.header_line_for_pandas(first)
    try:
        return _Frame(pd.read_csv(io.StringIO("\n".join([first] + [ln for _, ln in rows[1:]])), sep=sep,
                                  header=None, dtype=str, keep_default_na=False, skipinitialspace=True, engine="c"))
    except (pd.errors.ParserError, ValueError, _csv_error()) as exc:
        # pandas counts the lines it was given: name the file's line instead.
        reason = re.sub(r"line (\d+)", lambda m: f"line {rows[int(m[1]) - 1][0] if int(m[1]) <= len(rows) else m[1]}",
                        str(exc).splitlines()[0])
        hint = ("; if lines above the table are not part of it, skip them with skip_rows (--skip-rows N)"
                if "fields" in reason else "")
        raise InputFileError(f"{path}: not a readable CSV file ({reason}){hint}") from None


def _csv_error() -> type[Exception]:
    """The csv module's error type (csv imported when pandas' parser has failed)."""
    import csv

    return csv.Error


def header(path: str | Path) -> list[str]:
    """The header cells of a table as written (0, 1, ... without a header row).

    Parameters
    ----------
    path : str or Path
        The table.

    Returns
    -------
    list of str
        The header cells.

    Raises
    ------
    InputFileError
        When the file is not a readable table.
    """
    return _table(Path(path)).cells


def has_time(names: Iterable[object]) -> bool:
    """Whether a header (cells or bare names) has a column the reader takes as time.

    Parameters
    ----------
    names : iterable
        Header cells or names.

    Returns
    -------
    bool
        True when one of them names a time column (``time``, ``t``, with or without a unit).
    """
    return any(tabletext.split_cell(str(n))[0].lower() in TIME_NAMES for n in names)


def _index(table: _Table, column: str | int | float, path: Path, what: str) -> int:
    """The column a user named: whole header cell, then bare name, then 0-based index."""
    if isinstance(column, str):
        if column in table.cells:
            return table.cells.index(column)
        matches = [i for i, name in enumerate(table.names) if name == column]
        if len(matches) == 1:
            return matches[0]
        if matches:
            raise InputFileError(f"{path}: {what} {quote(column)} is ambiguous: it names columns "
                                 f"{', '.join(quote(table.cells[i]) for i in matches)}; give the whole header cell")
    try:
        index = int(column)
    except (TypeError, ValueError):
        raise InputFileError(
            f"{path}: no {what} named {column!r}; the columns are {', '.join(map(repr, table.cells))}"
        ) from None
    if not 0 <= index < len(table.cells):
        raise InputFileError(f"{path}: {what} index {index} is out of range; the file has columns "
                             f"0..{len(table.cells) - 1}")
    return index


def _time_index(table: _Table, time_column: str | int | None, path: Path) -> int | None:
    if time_column is not None:
        return _index(table, time_column, path, "time column")
    return next((i for i, name in enumerate(table.names) if name.lower() in TIME_NAMES), None)


def _numeric(table: _Table, index: int, path: Path) -> np.ndarray:
    frame, name = table.frame, table.names[index]
    cells = frame.column(index) if index < frame.columns else None
    if cells is None:
        raise InputFileError(f"{path}: column {quote(name)} has no values")
    values = np.array(cells, dtype=str)
    if table.thousands:
        values = _ungroup(values, table, index, path)
    if table.decimal == ",":
        values = np.char.replace(values, ",", ".")
    if "_" not in "".join(values.tolist()):  # float() accepts 1_0; a data file does not mean it
        try:
            out = values.astype(np.float64)  # the same correctly rounded parse as float()
        except ValueError:
            pass
        else:
            if np.isfinite(out).all():
                return out
    # Something is wrong: find the first bad cell, to name its line.
    out = np.empty(len(cells))
    for r, cell in enumerate(cells):
        value = cell.replace(".", "") if table.thousands else cell
        value = value.replace(",", ".") if table.decimal == "," else value
        try:
            if "_" in value:  # float() accepts 1_0; a data file does not mean it
                raise ValueError(value)
            out[r] = float(value)
        except ValueError:
            if table.encoding == "cp1252" and not cell.isascii():
                # Windows-1252 makes a character of almost any byte: one inside the numbers says
                # the bytes were never Windows-1252 tabletext.
                raise InputFileError(
                    f"{path}: not a text file in UTF-8 or Windows-1252: line {table.lines[r]} holds byte "
                    f"{tabletext.fallback_byte(cell)} (not UTF-8) in column {quote(name)}, where a number belongs"
                ) from None
            mixed = (" (a decimal comma, where other numbers of the table are written with a decimal point: "
                     "one file uses one or the other)") if table.decimal == "." and re.fullmatch(
                         r"[+-]?\d*,\d+(?:[eE][+-]?\d+)?", cell) else ""
            raise InputFileError(f"{path}: column {quote(name)} is not numeric: line {table.lines[r]} "
                                 f"holds {cell!r}{mixed}") from None
        if not math.isfinite(out[r]):
            raise InputFileError(f"{path}: column {quote(name)} holds {out[r]} at line {table.lines[r]}; "
                                 "all values must be finite")
    return out


def _ungroup(values: np.ndarray, table: _Table, index: int, path: Path) -> np.ndarray:
    """Cells with the thousands' dots taken out.

    A dot that does not group thousands is refused (1.5 in a table written 1.000,5 is not a number of that locale).
    """
    dotted = np.flatnonzero(np.char.find(values, ".") >= 0)
    grouped = re.compile(_GROUPED)
    for r in dotted:
        if not grouped.fullmatch(str(values[r])):
            raise InputFileError(f"{path}: column {quote(table.names[index])} is not numeric: line {table.lines[r]} "
                                 f"holds {str(values[r])!r} in a table whose numbers group thousands with '.' "
                                 "and use a decimal comma")
    return np.char.replace(values, ".", "") if dotted.size else values


def _times(table: _Table, index: int, path: Path) -> np.ndarray:
    """The time column in seconds."""
    times = _numeric(table, index, path)
    unit = table.units[index]
    scale = tabletext.seconds_per(unit)
    if scale is None:
        raise InputFileError(f"{path}: time column {quote(table.cells[index])} is in {unit!r}, not a unit of time "
                             f"this reader knows ({tabletext.TIME_UNIT_NAMES})")
    multiply, divide = scale
    with np.errstate(over="ignore"):
        seconds = times / divide if divide != 1 else times * multiply if multiply != 1 else times
    if not np.isfinite(seconds).all():
        raise InputFileError(f"{path}: time column {quote(table.cells[index])} overflows when converted to seconds")
    return seconds


def fs_from_times(times: np.ndarray, source: str) -> float:
    """Sampling frequency from sample times, checking that they are uniform.

    Parameters
    ----------
    times : numpy.ndarray
        The sample times [s].
    source : str
        What they come from (for messages).

    Returns
    -------
    float
        The sampling frequency [Hz].

    Raises
    ------
    InputFileError
        When there are fewer than 2 times, or they do not increase uniformly.
    """
    if times.size < 2:
        raise InputFileError(f"{source}: a time column needs at least 2 samples to give the sampling")
    if not np.all(np.diff(times) > 0):
        k = int(np.flatnonzero(np.diff(times) <= 0)[0]) + 1
        raise InputFileError(f"{source}: time does not increase at sample {k} ({times[k - 1]} s, then {times[k]} s)")
    # Least-squares grid t_k = t_0 + k dt: robust to the rounding of printed times.
    centred = np.arange(times.size) - (times.size - 1) / 2.0
    dt = float(centred @ (times - times.mean()) / (centred @ centred))
    deviation = np.abs(times - (times.mean() + dt * centred))
    worst = int(np.argmax(deviation))
    if deviation[worst] > UNIFORM_TOLERANCE * dt:
        raise InputFileError(
            f"{source}: time column is not uniformly spaced: sample {worst} at {times[worst]} s is "
            f"{deviation[worst]:.3g} s off the grid of {dt:.6g} s (tolerance {UNIFORM_TOLERANCE:g} of a step)"
        )
    if not (dt > 0 and math.isfinite(1.0 / dt)):
        raise InputFileError(f"{source}: the time step {dt:.3g} s is too small to give a sampling frequency")
    # 12 significant digits: printed times give 1000.0000000000002 Hz for 1 kHz; the rounding is
    # below 1e-12 of any rate, far inside what a time column can tell
    return float(f"{1.0 / dt:.12g}")


# A column shorter than this is not taken for a time base by its values alone: a few equally
# spaced rising numbers may be a piece of any signal; a recording's counter or clock is longer.
MIN_TIME_SAMPLES = 16


def looks_like_time(values: np.ndarray) -> bool:
    """Whether a column is a time base or a sample counter by its values.

    Uniform and increasing, at least MIN_TIME_SAMPLES samples: such a column is never the
    default signal, and not listed.

    Parameters
    ----------
    values : numpy.ndarray
        A column's values.

    Returns
    -------
    bool
        True for a uniform, increasing column of at least MIN_TIME_SAMPLES samples.
    """
    if values.size < MIN_TIME_SAMPLES:
        return False
    try:
        fs_from_times(values, "")
    except InputFileError:
        return False
    return True


def _rate_check(table: _Table, fs: float, what: str) -> tuple:
    """A warning when the preamble states a sampling rate other than ``fs`` (which wins)."""
    if table.rate is None or math.isclose(table.rate[0], fs, rel_tol=RATE_TOLERANCE):
        return ()
    rate, line = table.rate
    return (Diagnostic(WarningCode.TIME_STEP_MISMATCH, f"{what} gives {fs:.6g} Hz but the preamble states "
                       f"{rate:.6g} Hz ({line!r}); {fs:.6g} Hz is used"),)


def list_columns(path: str | Path, *, skip_rows: int | None = None,
                 time_column: str | int | None = None) -> list[dict[str, Any]]:
    """The signal columns of a table as ``list_channels`` entries, from one parse of the file.

    fs from the time column, else the preamble's rate, else None.

    Parameters
    ----------
    path : str or Path
        The table.
    skip_rows : int, optional
        Lines to skip before the header.
    time_column : str or int, optional
        The time column (not listed).

    Returns
    -------
    list of dict
        ``name``, ``fs``, ``samples``, ``unit`` of each signal column.

    Raises
    ------
    InputFileError
        The error of the last unreadable column, if none is readable.
    """
    path = Path(path)
    table = _table(path) if skip_rows is None else _table(path, skip_rows)
    time_index = _time_index(table, time_column, path)
    file_fs, time_error = (table.rate[0] if table.rate else None), None
    if time_index is not None:
        try:
            file_fs = fs_from_times(_times(table, time_index, path), str(path))
        except InputFileError as exc:
            time_error = exc
    out, error = [], None
    for index, name in enumerate(table.names):
        if index == time_index or name.lower() in TIME_NAMES:
            continue
        try:
            values = _numeric(table, index, path)
        except InputFileError as exc:
            error = exc
            continue
        if time_error is not None:
            error = time_error
            continue
        if looks_like_time(values):  # a counter or a second time column: read it by name if it is wanted
            continue
        out.append({"name": name, "fs": file_fs, "samples": int(values.size), "unit": table.units[index]})
    if not out and error is not None:
        raise error
    return out


def _default_column(table: _Table, time_index: int | None, path: Path) -> int:
    """The first column that is neither the time nor, by its values, a time base or a sample counter."""
    candidates = [i for i, n in enumerate(table.names) if i != time_index and n.lower() not in TIME_NAMES]
    for i in candidates:
        try:
            if not looks_like_time(_numeric(table, i, path)):
                return i
        except InputFileError:
            return i  # the read names what is wrong with it
    if candidates:
        raise InputFileError(f"{path}: every column besides the time steps uniformly upwards (a counter or a time "
                             f"base): {', '.join(map(repr, [table.cells[i] for i in candidates]))}; name the signal "
                             "with --channel")
    raise InputFileError(f"{path}: no signal column besides the time column(s) {', '.join(map(repr, table.cells))}")


def read_csv(path: str | Path, *, column: str | int | None = None, fs: float | None = None,
             time_column: str | int | None = None, skip_rows: int | None = None) -> Channel:
    """Read one signal column of a table; see the module docstring.

    Parameters
    ----------
    path : str or Path
        The table.
    column : str or int, optional
        Header cell, bare name or 0-based index; default the first column that is not time.
    fs : float, optional
        Sampling frequency [Hz]; must agree with a time column; needed when the file has
        neither a time column nor a rate in its preamble.
    time_column : str or int, optional
        The column that holds the time, when it is not named ``time`` or ``t``.
    skip_rows : int, optional
        Lines of the file to skip before the table (instead of finding the preamble).

    Returns
    -------
    Channel
        Named by the bare column name, ``unit_str`` the column's unit as written.
    """
    path = Path(path)
    # _table(path) alone when there is nothing to skip: the one-argument call is what wrappers of it see.
    table = _table(path) if skip_rows is None else _table(path, skip_rows)
    time_index = _time_index(table, time_column, path)
    if column is None:
        index = _default_column(table, time_index, path)
    else:
        index = _index(table, column, path, "column")
    if index == time_index:
        raise InputFileError(f"{path}: column {quote(table.cells[index])} is the time column, not a signal")
    values = _numeric(table, index, path)
    t0, warnings = 0.0, ()
    if time_index is not None:
        times = _times(table, time_index, path)
        file_fs = fs_from_times(times, str(path))
        t0 = float(times[0])
        if fs is not None:
            fs = _validate.positive_float(fs, "fs", "Hz")
            if not math.isclose(fs, file_fs, rel_tol=1e-6):
                raise InputFileError(f"{path}: --fs {fs:g} Hz disagrees with the time column ({file_fs:.6g} Hz)")
        fs = file_fs
        warnings = _rate_check(table, fs, f"the time column {quote(table.cells[time_index])}")
    elif fs is not None:
        fs = _validate.positive_float(fs, "fs", "Hz")
        warnings = _rate_check(table, fs, "the fs given")
    elif table.rate is not None:
        fs = table.rate[0]
    else:
        raise InputFileError(f"{path}: no 'time' or 't' column and no sampling rate in a preamble; give the sampling "
                             "frequency (fs), or name the time column (time_column)")
    return Channel(values=values, fs=fs, name=table.names[index], t0=t0, source=str(path),
                   unit_str=table.units[index], warnings=warnings)
