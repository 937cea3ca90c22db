"""MATLAB ``.mat`` files.

v4-v7 by ``scipy.io.loadmat`` (after the safety walk of :mod:`._matv5`), v7.3 (HDF5) by h5py.

The channels are the numeric vectors and matrix columns (``acc[0]``, ...); struct fields are
channels named ``rec.accel`` (nested structs ``a.b.c``; a v7.3 struct is an HDF5 group and
gets the same names). A scalar named ``fs``, ``Fs``, ``FS``, ``SampleRate`` or ``sample_rate``
(any case) gives the sampling of the channels next to it and below (``rec.fs`` for the
fields of ``rec``, a top-level one for all). A vector named ``t`` or ``time``, or any uniform
increasing vector, is a time base, not a channel: it gives t0, and fs (1 / its step) when no
rate is stored; a stored rate that disagrees with it by more than 0.1 % wins, with a warning.
"""

from __future__ import annotations

import io
import math
import zlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..diagnostics import Diagnostic, WarningCode
from ..errors import InputFileError
from . import _matv5
from ._capture import library_messages, reader_warning
from ._channel import Channel
from ._files import check_exists
from ._hdf5guard import SIGNATURE
from ._messages import quote, reason
from ._table import TableEntry, last_part_matches, matrix_columns, numeric_1d, pick, stored_fs, table_channel
from .containers import _h5_attr, _Heaps, h5_numeric, h5_open, h5_text_attr
from .csvfile import fs_from_times

FS_NAMES = frozenset({"fs", "samplerate", "sample_rate"})  # compared in lower case
TIME_NAMES = frozenset({"t", "time"})
# A stored fs and a time base's 1/step may differ by this fraction before it is said.
FS_TOLERANCE = 1e-3
# A vector shorter than this is not taken for a time base by its values alone (any two numbers are
# "uniformly spaced").
MIN_TIME_BASE = 3


@dataclass
class _Variable:
    name: str  # 'rec.accel' for a struct field
    value: object
    unit: str = ""
    fs: object = None  # an fs attribute of the variable itself (v7.3 / HDF5)

    @property
    def scope(self) -> str:
        """The struct holding the variable ('' at the top level)."""
        return self.name.rpartition(".")[0]

    @property
    def last(self) -> str:
        return self.name.rpartition(".")[2]


def _mat_errors() -> tuple:
    """What scipy.io.loadmat raises on a malformed file.

    MatReadError (an Exception), ValueError, TypeError, KeyError (an unknown v4 type code), IndexError, OSError/EOFError
    (data missing), zlib.error, OverflowError, NotImplementedError, UnicodeDecodeError (a ValueError: a field name not
    UTF-8).
    """
    from scipy.io.matlab import MatReadError

    return (MatReadError, ValueError, TypeError, KeyError, IndexError, OSError, EOFError, zlib.error, OverflowError,
            NotImplementedError)


def _is_hdf5(raw: bytes) -> bool:
    """HDF5's superblock signature at offset 0, 512, 1024, 2048, ... (where HDF5 looks for it)."""
    offset = 0
    while offset + 8 <= len(raw):
        if raw[offset : offset + 8] == SIGNATURE:
            return True
        offset = 512 if offset == 0 else offset * 2
    return False


def _variables(path: Path) -> tuple[list[_Variable], tuple]:
    """Every variable of a MATLAB file (struct fields flattened), and what the library warned."""
    check_exists(path)
    try:
        raw = path.read_bytes()  # parsed from memory: a declared size gives the bytes there are, not a buffer
    except OSError as exc:
        raise InputFileError(f"{path}: cannot be read ({exc.strerror})") from None
    if not raw:
        raise InputFileError(f"{path}: file is empty")
    if len(raw) < 20:
        raise InputFileError(f"{path}: not a readable MATLAB file (truncated: {len(raw)} bytes)")
    structs: list[str] = []
    if 0 in raw[:4]:
        version, names = 4, None  # v4 files start with a type code with a zero byte; read in pure Python
    elif len(raw) >= 128 and raw[124:128][int(raw[126] == ord("I"))] == 1:
        version = 5
        try:
            names, structs = _matv5.variables_to_read(raw, path)
        except InputFileError:
            if _is_hdf5(raw):
                return _variables_v73(path)
            raise
    elif _is_hdf5(raw):  # v7.3 (version 2 in the header) or a bare HDF5 file
        return _variables_v73(path)
    else:
        raise InputFileError(f"{path}: not a readable MATLAB file (no v4, v5-v7 or v7.3 header)")
    try:
        data, warnings = _loadmat(raw, names, structs)
    except _mat_errors() as exc:
        if _is_hdf5(raw):
            return _variables_v73(path)
        # A KeyError is the v4 reader's lookup of the header's type code.
        why = f"unknown type code {exc.args[0]}" if isinstance(exc, KeyError) and exc.args else reason(exc)
        raise InputFileError(f"{path}: not a readable MATLAB v{version} file ({why})") from None
    out: list[_Variable] = []
    _flatten(data, "", out)
    return out, warnings


def _loadmat(raw: bytes, names: list[str] | None, structs: list[str]) -> tuple[dict[str, Any], tuple[Diagnostic, ...]]:
    """Loadmat of the variables ``names`` and ``structs`` (structs as dicts).

    If a struct makes scipy raise (a field name that is not UTF-8, data that do not fill a field's shape), the others
    alone, with a warning that says which were left out.
    """
    import scipy.io

    wanted = None if names is None else names + structs
    try:
        with library_messages() as said:
            data = scipy.io.loadmat(io.BytesIO(raw), variable_names=wanted, simplify_cells=True)
        return data, reader_warning("scipy.io.loadmat", said)
    except _mat_errors() as exc:
        if not structs:
            raise
        why = reason(exc)
    with library_messages() as said:
        data = scipy.io.loadmat(io.BytesIO(raw), variable_names=names, simplify_cells=True)
    left_out = Diagnostic(WarningCode.READER_WARNING, f"struct(s) {', '.join(map(quote, structs))} not read: "
                          f"scipy.io.loadmat failed on them ({why})")
    return data, (left_out,) + reader_warning("scipy.io.loadmat", said)


def _flatten(data: dict, prefix: str, out: list) -> None:
    for key, value in data.items():
        if not prefix and key.startswith("__"):  # __header__, __version__, __globals__
            continue
        if isinstance(value, dict):  # a struct (simplify_cells)
            _flatten(value, f"{prefix}{key}.", out)
        else:
            out.append(_Variable(f"{prefix}{key}", value))


def _variables_v73(path: Path) -> tuple[list[_Variable], tuple]:
    """The numeric variables of a v7.3 file (a struct is a group: its fields are named ``group.field``).

    MATLAB's own groups (``#refs#``, ``#subsystem#``) are skipped, as are char data (stored as
    uint16) and empty arrays (stored as their dimensions, marked ``MATLAB_empty``). A file
    attribute ``fs`` counts as a top-level ``fs``.
    """
    f = h5_open(path)
    heaps = _Heaps(path)
    out: list[_Variable] = []
    with f, library_messages("h5py") as said:
        for name, obj, value in h5_numeric(f, path):
            if name.startswith("#"):
                continue
            where = f"dataset {quote(name)}"
            if h5_text_attr(obj, "MATLAB_class", path, where, heaps) == "char":
                continue
            if _h5_attr(obj, "MATLAB_empty", path, where, heaps) is not None:
                continue
            out.append(_Variable(name.replace("/", "."), value, h5_text_attr(obj, "unit", path, where, heaps) or "",
                                 _h5_attr(obj, "fs", path, where, heaps)))
        file_fs = _h5_attr(f, "fs", path, "the file", heaps)
    if file_fs is not None:
        out.insert(0, _Variable("fs", file_fs))
    return out, reader_warning("h5py", said)


@dataclass
class _TimeBase:
    name: str
    times: np.ndarray
    named: bool  # called t or time (or given as time_column), not found by its values


def _uniform(values: np.ndarray) -> bool:
    if values.size < MIN_TIME_BASE:
        return False
    try:
        _fs_of(values, "", Path())
    except InputFileError:
        return False
    return True


def _fs_of(times: np.ndarray, name: str, path: Path) -> float:
    """1 / the step of a time base, checked uniform as a table's time column is (csvfile.fs_from_times)."""
    where = f"{path}: time variable {quote(name)}"
    if not np.isfinite(times).all():
        k = int(np.flatnonzero(~np.isfinite(times))[0])
        raise InputFileError(f"{where} holds {times[k]} at sample {k}")
    with np.errstate(all="ignore"):  # times near the float range: the result is checked instead
        fs = fs_from_times(times, where)
    if not (math.isfinite(fs) and fs > 0):
        raise InputFileError(f"{where} gives no sampling frequency (1 / its step is {fs})")
    return fs


def _tables(variables: list[_Variable], path: Path, time_column: str | int | None = None
            ) -> tuple[dict[str, TableEntry], dict[str, _TimeBase], _TimeBase | None, dict[str, Any]]:
    """The channel table, the time bases, the chosen time base and the stored rates.

    (channels as name -> (samples, fs, unit, warnings, t0), time bases by name, the time base
    ``time_column`` names, the stored rates by scope). The time bases are not channels (not listed,
    never the default) but can be read by name (:func:`_base_entry`).
    """
    rates: dict[str, tuple[float, str]] = {}  # scope -> (fs, name of the variable it comes from)
    vectors, times, others = [], {}, []
    for v in variables:
        if v.last.lower() in FS_NAMES:
            fs = stored_fs(v.value, path, f"variable {quote(v.name)}")
            assert fs is not None  # a variable read from a file holds a value (stored_fs: None for an absent one)
            if v.scope in rates and not math.isclose(rates[v.scope][0], fs, rel_tol=1e-12):
                first, where = rates[v.scope]
                raise InputFileError(f"{path}: {quote(where)} = {first:g} Hz and {quote(v.name)} = {fs:g} Hz disagree; "
                                     "which is the sampling frequency?")
            rates.setdefault(v.scope, (fs, v.name))
        else:
            others.append(v)
    for v in others:  # after every rate is known: a ramp that disagrees with its scope's rate is a channel
        one = numeric_1d(v.value)
        if one is not None and (v.last.lower() in TIME_NAMES or _time_like(one, v.scope, rates)):
            times[v.name] = _TimeBase(v.name, one, v.last.lower() in TIME_NAMES)
        else:
            vectors.append(v)
    chosen = None
    if time_column is not None:
        chosen = _time_variable(str(time_column), times, vectors, path)
        times[chosen.name] = chosen
        vectors = [v for v in vectors if v.name != chosen.name]
    channels = {}
    for v in vectors:
        columns = matrix_columns(v.name, v.value)
        if len(columns) > 1:  # a matrix [t, a, ...]: a column of times is its time base, not a channel
            for name, array in columns:
                if name not in times and (chosen is None or chosen.name != name) and _time_like(array, v.scope, rates):
                    times[name] = _TimeBase(name, array, False)
        for name, array in columns:
            if name not in times:
                channels[name] = _entry(name, array, v, rates, times, chosen, path)
    return channels, times, chosen, rates


def _scope_rate(scope: str, rates: dict[str, Any]) -> Any:
    """The stored rate that applies in ``scope`` (the nearest enclosing one), or None."""
    while True:
        if scope in rates:
            return rates[scope][0]
        if not scope:
            return None
        scope = scope.rpartition(".")[0]


def _time_like(values: np.ndarray, scope: str, rates: dict) -> bool:
    """A vector that is a time base by its values.

    Uniform and increasing, and, where a rate is stored for its scope, stepping at that rate (a ramp at another rate is
    a signal, not the time).
    """
    if not _uniform(values):
        return False
    rate = _scope_rate(scope, rates)
    if rate is None:
        return True
    step = (values[-1] - values[0]) / (values.size - 1)
    return step > 0 and abs(1.0 / step - rate) <= FS_TOLERANCE * rate


def _base_entry(base: _TimeBase, rates: dict, path: Path) -> TableEntry:
    """A time base read as a channel: its own time base."""
    return _entry(base.name, base.times, _Variable(base.name, base.times), rates, {base.name: base}, base, path)


def _time_variable(column: str, times: dict, vectors: list[_Variable], path: Path) -> _TimeBase:
    """The vector ``time_column`` names (exactly or by the unique last part of its name)."""
    candidates = {t: times[t].times for t in times}
    candidates.update((v.name, a) for v in vectors if (a := numeric_1d(v.value)) is not None)
    found = [column] if column in candidates else last_part_matches(list(candidates), column)
    if len(found) != 1:
        what = "is ambiguous among" if found else "names none of"
        listed = found or list(candidates)
        raise InputFileError(f"{path}: time_column {column!r} {what} the vectors {', '.join(map(quote, listed))}")
    return _TimeBase(found[0], candidates[found[0]], True)


def _entry(name: str, array: np.ndarray, v: _Variable, rates: dict[str, Any], times: dict[str, _TimeBase],
           chosen: _TimeBase | None, path: Path) -> TableEntry:
    """(samples, fs, unit, warnings, t0) of one channel.

    fs from its own attribute or the nearest scope's rate, else from its time base; t0 from the time base.
    """
    stored, source = (stored_fs(v.fs, path, f"variable {quote(v.name)} attribute"), "its fs attribute")
    scope = v.scope
    while stored is None:
        if scope in rates:
            stored, source = rates[scope][0], quote(rates[scope][1])
            break
        if not scope:
            break
        scope = scope.rpartition(".")[0]
    base = _time_base(array.size, v.scope, times, chosen)
    if base is None:
        return TableEntry(array, stored, v.unit, (), 0.0)
    warnings = []
    try:
        fs_t = _fs_of(base.times, base.name, path)
    except InputFileError as exc:
        if stored is None:
            raise
        fs_t = None
        warnings.append(Diagnostic(WarningCode.TIME_STEP_MISMATCH, f"channel {quote(name)}: its time variable "
                                   f"{quote(base.name)} is not a uniform time base ({str(exc).rpartition(': ')[2]}); "
                                   f"the sampling is {stored:g} Hz from {source}"))
    if stored is not None and fs_t is not None and abs(fs_t - stored) > FS_TOLERANCE * stored:
        warnings.append(Diagnostic(WarningCode.TIME_STEP_MISMATCH, f"channel {quote(name)}: its time variable "
                                   f"{quote(base.name)} steps by {1 / fs_t:.6g} s ({fs_t:.6g} Hz) but {source} gives "
                                   f"{stored:g} Hz; {stored:g} Hz is used"))
    return TableEntry(array, stored if stored is not None else fs_t, v.unit, tuple(warnings), float(base.times[0]))


def _time_base(n: int, scope: str, times: dict[str, _TimeBase], chosen: _TimeBase | None) -> _TimeBase | None:
    """The time base of a channel of ``n`` samples in ``scope``.

    The one given (time_column), else one of the same length in the nearest enclosing scope, a ``t`` or ``time`` before
    one found by its values.
    """
    if chosen is not None and chosen.times.size == n:
        return chosen
    while True:
        here = [t for t in times.values() if t.name.rpartition(".")[0] == scope and t.times.size == n]
        if here:
            return next((t for t in here if t.named), here[0])
        if not scope:
            return None
        scope = scope.rpartition(".")[0]


def mat_channels(path: str | Path) -> dict[str, TableEntry]:
    """The channels of a MATLAB file, name -> (samples, fs or None, unit, warnings, t0); time bases are not among them.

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
    path = Path(path)
    variables, warnings = _variables(path)
    return _with(_tables(variables, path)[0], warnings)


def read_mat(path: str | Path, *, column: str | int | None = None, fs: float | None = None,
             time_column: str | int | None = None) -> Channel:
    """A channel of a ``.mat`` file (see the module docstring).

    ``fs`` from the call overrides the file's; ``time_column`` names the time variable.

    Parameters
    ----------
    path : str or Path
        The file.
    column : str or int, optional
        Channel name (or the unique last part of one) or 0-based index; default the first channel.
    fs : float, optional
        Sampling frequency [Hz]; overrides the file's (required when it gives none).
    time_column : str or int, optional
        The time variable (full name, or the unique last part of it).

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
    variables, warnings = _variables(path)
    channels, bases, chosen, rates = _tables(variables, path, time_column)
    channels = _with(channels, warnings)
    if column is not None and str(column) not in channels and _is_name(column):
        found = [str(column)] if str(column) in bases else last_part_matches(list(bases), str(column))
        if len(found) == 1 and not last_part_matches(list(channels), str(column)):  # a time base, asked for by name
            entry = _with({found[0]: _base_entry(bases[found[0]], rates, path)}, warnings)[found[0]]
            return table_channel(entry, found[0], fs, path)
    if not channels and bases:
        raise InputFileError(f"{path}: no numeric channel in the file besides the time base(s) "
                             f"{', '.join(map(quote, bases))}")
    name = pick(channels, column, path)
    samples = channels[name][0].size
    if chosen is not None and chosen.times.size != samples:
        raise InputFileError(f"{path}: the time variable {quote(chosen.name)} has {chosen.times.size} samples, "
                             f"channel {quote(name)} {samples}")
    return table_channel(channels[name], name, fs, path)


def _is_name(column: Any) -> bool:
    """A column that is no index (an index picks among the listed channels only)."""
    try:
        int(column)
    except (TypeError, ValueError):
        return True
    return False


def _with(table: dict, warnings: tuple) -> dict:
    """The table with the file's warnings added to every entry's own."""
    if not warnings:
        return table
    return {n: e._replace(warnings=warnings + e.warnings) for n, e in table.items()}

