"""LabVIEW Measurement files (``.lvm``).

Read as NI's "Specification for the LabVIEW Measurement File" lays them out, with the choices
made where it leaves room.

File and segment headers
    The file header starts with ``LabVIEW Measurement`` and ends at ``***End_of_Header***``.
    ``Separator`` gives the column separator (the character after the tag: tab or comma),
    ``Decimal_Separator`` the decimal mark (when absent: ``.``, or ``,`` if the segment's
    numbers are written so), ``Multi_Headings`` whether every packet has its own segment
    header. A later ``LabVIEW Measurement`` line (files appended) starts a new file header.
    A segment is a segment header (``Channels``, ``Samples``, ``X0``, ``Delta_X``,
    ``X_Dimension``, ``Y_Unit_Label``, ...: each value in the same column as its channel's
    data), ``***End_of_Header***``, the channel-name row, then data rows up to a blank line.
    ``***Start_Special***`` ... ``***End_Special***`` blocks are skipped. A file without the
    ``LabVIEW Measurement`` line is read as lvm-read reads it, with a warning.

Columns
    Column 0 is the X column: ``X_Value`` or an empty cell (X_Columns ``No`` leaves it blank;
    ``One`` holds the x values of the first longest channel). Another ``X_Value`` column is the
    X column of the channel after it (X_Columns ``Multi``). A last ``Comment`` column holds
    text and is skipped. Every other column is a channel (``column N`` when unnamed; a name
    repeated inside a segment becomes ``name (column N)``).

Samples, sampling, unit
    A channel's samples are its cells down to its last number: blank cells after it pad a
    channel with fewer ``Samples`` than the longest. Its fs is 1/``Delta_X`` when its
    ``X_Dimension`` is ``Time`` (the default; ``X_Unit_Label`` ms/us/ns scale it), none
    otherwise; its unit ``Y_Unit_Label``; its t0 ``X0``. Fewer samples than ``Samples``
    promises is a file cut short: warning TRUNCATED (and a last line without its newline is
    dropped, being cut too). Data after a blank line with no header of its own continues the
    channels of the last header; with ``Multi_Headings No`` (later packets carry no header)
    that, and blank cells between packets of a padded channel, are normal; with ``Yes`` more
    samples than ``Samples`` give a warning and a blank cell inside a channel is refused.

Time
    X columns and a channel named ``time`` or ``t`` are not the sampling (``Delta_X`` is); one
    whose step disagrees with a channel's ``Delta_X`` by more than 0.1 % gives that channel a
    TIME_STEP_MISMATCH warning naming both rates. ``time_column`` (a channel, or ``X_Value``
    for the channel's own X column) makes that column's uniform step the sampling and its
    first value t0.

Several segments
    A channel name present in every segment, with the same sampling, X_Dimension and unit,
    each segment continuing the one before (its start, from ``Date``/``Time`` and ``X0``, one
    step after the previous segment's last sample; when the starts cannot be told they are
    taken to continue), is one channel: the segments' samples joined in file order. Otherwise
    a name found in several segments gives one channel per segment, ``name (segment k)``
    (k from 1); a name found in one segment keeps its name.

lvm-read first
    A single-segment, single-packet file whose channel-name row begins with ``X_Value``, with
    one X column, complete channels of equal length, no ``time`` channel and nothing cut takes
    its samples from lvm-read (given the text: no pickle cache is read or written), checked
    against the layout above; every other file is read by this module alone (lvm-read would
    misplace Multi X columns and padded channels, and ignores what the headers say).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from datetime import date
from pathlib import Path
from typing import Any

import numpy as np

from .. import _validate
from ..diagnostics import Diagnostic, WarningCode
from ..errors import InputFileError
from . import _lvmtext
from ._channel import Channel
from ._messages import quote
from ._table import TableEntry, from_channels, fs_from_increment, pick
from .csvfile import TIME_NAMES, fs_from_times

# A time channel or X column whose step differs from Delta_X by more than this is reported.
STEP_TOLERANCE = 1e-3
_TIME_UNITS = {"": 1.0, "s": 1.0, "sec": 1.0, "seconds": 1.0, "default si unit": 1.0, "ms": 1e-3, "us": 1e-6,
               "\u00b5s": 1e-6, "\u03bcs": 1e-6, "ns": 1e-9}


@dataclass
class _Column:
    """One channel (of one segment, or of several joined)."""

    name: str
    label: str
    origins: list  # (segment, data column) pairs
    values: np.ndarray
    fs: float | None
    unit: str
    t0: float
    start: tuple | None  # (day ordinal, seconds) of its first sample, when the header tells
    dimension: str
    x: np.ndarray | None  # its X column's values, row by row
    warnings: list
    steps: list  # (origin of the time column or "X_Value", TIME_STEP_MISMATCH warning)


def _stamp(day: str, clock: str) -> tuple | None:
    """(day ordinal, seconds since midnight) of a segment header's Date (YYYY/MM/DD) and Time (HH:MM:SS.f)."""
    try:
        y, mo, d = (int(p) for p in day.split("/"))
        h, mi, s = clock.replace(",", ".").split(":")
        return date(y, mo, d).toordinal(), int(h) * 3600 + int(mi) * 60 + float(s)
    except (ValueError, OverflowError):
        return None


def _step(times: np.ndarray) -> float | None:
    """The uniform step of a time column, or None if it has none."""
    if not np.isfinite(times).all():
        return None
    try:
        return 1.0 / fs_from_times(np.asarray(times), "")
    except InputFileError:
        return None


def _mismatch(step: float, col: _Column, what: str, flag: str) -> Diagnostic | None:
    """TIME_STEP_MISMATCH when ``step`` and the channel's Delta_X disagree by more than STEP_TOLERANCE."""
    assert col.fs is not None  # compared for channels sampled in time only
    period = 1.0 / col.fs
    if abs(step - period) <= STEP_TOLERANCE * period:
        return None
    return Diagnostic(WarningCode.TIME_STEP_MISMATCH, f"{what} steps {step:.6g} s ({1 / step:.6g} Hz) but channel "
                      f"{quote(col.name)} declares Delta_X {period:.6g} s ({col.fs:.6g} Hz); {flag}")


def _segment_columns(seg: _lvmtext.Segment, path: Path, many: bool, lvm_text: str | None) -> list[_Column]:
    """The channels of one segment (see the module docstring for the rules)."""
    st, labels, note = seg.settings, list(seg.labels), f" (segment {seg.number})" if many else ""
    while len(labels) > 1 and not labels[-1]:  # trailing separators name no column
        labels.pop()
    if st.x_columns.lower() == "no" and labels[0] not in ("", "X_Value"):
        raise InputFileError(f"{path}: segment {seg.number}: the channel-name row begins with {quote(labels[0])}, not "
                             "X_Value or an empty cell (X_Columns No leaves the first column blank)")
    comment = len(labels) - 1 if len(labels) > 1 and labels[-1] == "Comment" else None
    x_cols = [0] + [c for c in range(1, len(labels)) if labels[c] == "X_Value"]
    chans = [c for c in range(1, len(labels)) if c not in x_cols and c != comment]
    decimal = _lvmtext.decimal_mark(seg, chans)
    cell = lambda row, c: row[c] if c < len(row) else ""  # noqa: E731  (a short row: blank cells)

    def filled(c: Any, rows: Any) -> Any:
        """Rows holding channel c's samples: blank cells after the last number pad a short channel."""
        idx = [k for k, (_, row) in enumerate(rows) if cell(row, c)]
        if idx and idx[-1] + 1 != len(idx) and st.multi_headings:  # spec: one packet, one header
            gap = next(k for k in range(len(rows)) if not cell(rows[k][1], c))
            raise InputFileError(f"{path}: line {rows[gap][0]}: a blank cell inside channel {quote(labels[c])}")
        return idx

    declared = {c: _lvmtext.count(cell(seg.header.get("Samples", []), c), f"Samples of {quote(labels[c])}", path)
                for c in chans}
    rows = seg.rows
    filled_rows = {c: filled(c, rows) for c in chans}
    short = [c for c in chans if (want := declared[c]) is not None and len(filled_rows[c]) < want]
    if short and seg.cut:  # the file ends inside its last line: that line is cut too
        rows = rows[:-1]
        filled_rows = {c: filled(c, rows) for c in chans}
    given = None
    if lvm_text is not None and seg.packets == 1 and labels[0] == "X_Value" and len(x_cols) == 1 and not short \
            and all(len(filled_rows[c]) == len(rows) == declared[c] for c in chans) \
            and not any(labels[c].lower() in TIME_NAMES for c in chans):
        given = _lvm_read(lvm_text, labels, chans, len(rows))
    columns, seen = [], set()
    for c in chans:
        name = labels[c] or f"column {c}"
        name = f"{name} (column {c})" if name in seen else name
        seen.add(name)
        head = {tag: cell(seg.header.get(tag, []), c) for tag in ("Delta_X", "X0", "X_Dimension", "Y_Unit_Label",
                                                                   "X_Unit_Label", "Date", "Time")}
        idx = filled_rows[c]
        where = lambda k, c=c, idx=idx, name=name: f"line {rows[idx[k]][0]}: channel {quote(name)}"  # noqa: E731
        values = given[c] if given else _lvmtext.numbers([rows[k][1][c] for k in idx], decimal, where, path)
        warnings = []
        if head["X_Unit_Label"].lower() not in _TIME_UNITS:
            warnings.append(Diagnostic(WarningCode.READER_WARNING, f"channel {quote(name)}{note}: X_Unit_Label "
                                       f"{quote(head['X_Unit_Label'])} is not known; Delta_X taken in seconds"))
        scale = _TIME_UNITS.get(head["X_Unit_Label"].lower(), 1.0)
        dimension = head["X_Dimension"] or "Time"
        delta = _lvmtext.number(head["Delta_X"], decimal, f"channel {quote(name)}{note} Delta_X", path)
        fs = fs_from_increment(None if delta is None else delta * scale, path, f"channel {quote(name)} Delta_X") \
            if dimension.lower() == "time" else None
        x0 = _lvmtext.number(head["X0"], decimal, f"channel {quote(name)}{note} X0", path, 0.0) * scale
        stamp = _stamp(head["Date"], head["Time"])
        start = (0, x0) if st.absolute else (stamp[0], stamp[1] + x0) if stamp else None
        n, promised = values.size, declared[c]
        if promised is not None and n < promised:
            cut = " (its last line, cut, dropped)" if rows is not seg.rows else ""
            warnings.append(Diagnostic(WarningCode.TRUNCATED, f"channel {quote(name)}{note}: the header promises "
                                       f"{promised} samples, the file holds {n}{cut}: the file is cut short"))
        elif promised is not None and n > promised and st.multi_headings:
            warnings.append(Diagnostic(WarningCode.READER_WARNING, f"channel {quote(name)}{note}: the file holds {n} "
                                       f"samples, more than the {promised} of its header's Samples; all are read"
                                       + (f" ({seg.packets} packets, only the first with a header, though "
                                          "Multi_Headings is Yes)" if seg.packets > 1 else "")))
        xc = max(x for x in x_cols if x < c)
        xcells = [cell(rows[k][1], xc) for k in idx]
        x: np.ndarray | None = None
        if xcells and all(xcells):
            x = _lvmtext.numbers(xcells, decimal, lambda k: f"line {rows[idx[k]][0]}: X column {xc}", path)
        unit = "" if head["Y_Unit_Label"] == "Default SI Unit" else head["Y_Unit_Label"]  # spec: the default label
        timed = dimension.lower() == "time"
        columns.append(_Column(name, labels[c], [(seg.number, c)], values, fs, unit, x0 if timed else 0.0, start,
                               dimension.lower(), x, warnings, []))
    _check_steps(columns, len(x_cols) > 1, note)
    return columns


def _check_steps(columns: list[_Column], multi: bool, note: str) -> None:
    """TIME_STEP_MISMATCH warnings.

    X columns (Multi: each channel's own; One: the X column, which belongs to the first longest channel, for the
    channels sampled as that one) and a time channel.
    """
    if not columns:
        return
    timed = [c for c in columns if c.fs]
    owner = max(columns, key=lambda c: c.values.size)
    for col in timed:
        same_rate = owner.fs and col.fs and math.isclose(col.fs, owner.fs)
        if col.x is not None and col.x.size >= 2 and (multi or same_rate):
            step = _step(col.x)
            d = step and _mismatch(step, col, f"the X column{note}", "fs is taken from Delta_X (give "
                                   "--time-column X_Value to take it from the X column)")
            if d:
                col.steps.append(("X_Value", d))
    clock = next((c for c in columns if c.label.lower() in TIME_NAMES and c.values.size >= 2), None)
    step = _step(clock.values) if clock is not None else None
    if clock is None or step is None:
        return
    for col in timed:
        d = col is not clock and _mismatch(step, col, f"channel {quote(clock.name)}{note}", "fs is taken "
                                           "from Delta_X (name that channel as the time column to take "
                                           "it from there)")
        if d:
            col.steps.append((clock.origins[0], d))


def _lvm_read(text: str, labels: list, chans: list, nrows: int) -> dict | None:
    """Channel column -> samples as lvm-read reads them, or None.

    lvm-read reads them from the text (no pickle cache); None if it fails or disagrees with the
    layout read here.
    """
    import lvm_read

    try:
        data = lvm_read.read_str(text)
        block = np.asarray(data[0]["data"], dtype=np.float64)
        names = [str(n).strip() for n in data[0]["Channel names"]]
        first = 1 if data.get("X_Columns") == "No" else 0
    except Exception:  # lvm-read raises many types on files it cannot read (a narrow catch: one parse call)
        return None
    out = {}
    for c in chans:
        j = c - first
        if block.ndim != 2 or block.shape[0] != nrows or not 0 <= j < min(block.shape[1], len(names)) \
                or names[j] != labels[c] or not np.isfinite(block[:, j]).all():
            return None
        out[c] = block[:, j].copy()
    return out


def _contiguous(group: list) -> bool:
    """Whether one name's columns of every segment make one record (see the module docstring)."""
    first = group[0]
    for prev, col in zip(group, group[1:]):
        if (col.fs, col.unit, col.dimension) != (first.fs, first.unit, first.dimension):
            return False
        if first.fs and prev.start and col.start:
            gap = (col.start[0] - prev.start[0]) * 86400.0 + col.start[1] - prev.start[1] - prev.values.size / first.fs
            if abs(gap) > 0.5 / first.fs:
                return False
    return True


def _columns(path: Path) -> dict:
    """Every channel of the file as name -> _Column."""
    text = _lvmtext.read_text(path)
    magic = text.startswith(_lvmtext.MAGIC)
    try:
        segments, plain = _lvmtext.parse(text, path)
        if not segments:
            raise InputFileError(f"{path}: truncated LVM file (no channel header)")
        many = len(segments) > 1
        per_segment = [_segment_columns(s, path, many, text if plain and magic and not many else None)
                       for s in segments]
    except InputFileError:
        if not magic:
            raise InputFileError(f"{path}: not a LabVIEW measurement file (no 'LabVIEW Measurement' header)") from None
        raise
    groups: dict[str, list[Any]] = {}
    for col in (c for cols in per_segment for c in cols):
        groups.setdefault(col.name, []).append(col)
    table = {}
    for name, group in groups.items():
        if len(group) == 1:
            table[name] = group[0]
        elif len(group) == len(segments) and _contiguous(group):  # one record, written in segments
            xs = None if any(c.x is None for c in group) else np.concatenate([c.x for c in group])
            table[name] = replace(group[0], origins=[o for c in group for o in c.origins], x=xs,
                                  values=np.concatenate([c.values for c in group]),
                                  warnings=[w for c in group for w in c.warnings],
                                  steps=[s for c in group for s in c.steps])
        else:
            for col in group:
                each = f"{name} (segment {col.origins[0][0]})"
                table[each] = replace(col, name=each)
    if not magic:
        missing = Diagnostic(WarningCode.READER_WARNING, "the file has no 'LabVIEW Measurement' header; read with the "
                             "specification's defaults")
        for col in table.values():
            col.warnings.insert(0, missing)
    return table


def lvm_channels(path: str | Path) -> dict[str, TableEntry]:
    """Channels of an ``.lvm`` file as name -> (samples, fs or None, unit, warnings).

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
    return {name: TableEntry(c.values, c.fs, c.unit, tuple(c.warnings) + tuple(d for _, d in c.steps))
            for name, c in _columns(Path(path)).items()}


def read_lvm(path: str | Path, *, column: str | int | None = None, fs: float | None = None,
             time_column: str | int | None = None) -> Channel:
    """A channel of a LabVIEW ``.lvm`` file; see the module docstring.

    Parameters
    ----------
    path : str or Path
        The file.
    column : str or int, optional
        Channel name or 0-based index (as ``list_channels`` lists them); default the first
        channel with samples that is not named ``time``/``t`` nor the time column.
    fs : float, optional
        Sampling frequency [Hz], over the file's (refused if it disagrees with ``time_column``).
    time_column : str or int, optional
        The channel holding the time, or ``X_Value`` for the channel's X column: its uniform
        step gives fs and its first value t0.

    Returns
    -------
    Channel
        The channel.

    Raises
    ------
    InputFileError
        When the file is not a readable ``.lvm`` file, or the channel is missing or unusable.
    """
    path = Path(path)
    columns = _columns(path)
    clock_name = None
    if time_column is not None:
        # an X_Value column is never a channel: the name means the channel's own X column
        clock_name = "X_Value" if time_column == "X_Value" else pick(columns, time_column, path)
    if column is None:
        usable = [n for n, c in columns.items() if n != clock_name and c.values.size]
        column = next((n for n in usable if columns[n].label.lower() not in TIME_NAMES), usable[0] if usable else None)
    name = pick(columns, column, path)
    col = columns[name]
    if name == clock_name:
        raise InputFileError(f"{path}: channel {quote(name)} is the time column, not a signal")
    file_fs, t0, steps = col.fs, col.t0, col.steps
    if clock_name is not None:
        times = col.x if clock_name == "X_Value" else columns[clock_name].values
        origins = [o[0] for o in col.origins]
        if clock_name != "X_Value" and [o[0] for o in columns[clock_name].origins] != origins:
            raise InputFileError(f"{path}: time column {quote(clock_name)} is not in the segment(s) of channel "
                                 f"{quote(name)}")
        if times is None or times.size < 2:
            raise InputFileError(f"{path}: time column {quote(clock_name)} of channel {quote(name)} holds no times "
                                 "(X_Columns No leaves the X column blank)")
        if not np.isfinite(times).all():
            raise InputFileError(f"{path}: time column {quote(clock_name)} holds {times[~np.isfinite(times)][0]}")
        file_fs = fs_from_times(times, f"{path}: time column {quote(clock_name)}")
        t0 = float(times[0])
        own = {"X_Value"} if clock_name == "X_Value" else set(columns[clock_name].origins)
        steps = [(src, d) for src, d in col.steps if src not in own]
        d = col.fs and _mismatch(1.0 / file_fs, col, f"time column {quote(clock_name)}", "fs is taken from the time "
                                 "column, as asked")
        steps += [("", d)] if d else []
        if fs is not None and not math.isclose(_validate.positive_float(fs, "fs", "Hz"), file_fs, rel_tol=1e-6):
            raise InputFileError(f"{path}: --fs {float(fs):g} Hz disagrees with time column {quote(clock_name)} "
                                 f"({file_fs:.6g} Hz)")
    warnings = tuple(col.warnings) + tuple(d for _, d in steps)
    channel = from_channels({name: TableEntry(col.values, file_fs, col.unit, warnings)}, name, fs, path)
    if not col.values.size:
        raise InputFileError(f"{path}: channel {quote(name)} holds no samples")
    return replace(channel, t0=t0)
