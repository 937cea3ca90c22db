"""One channel read from any file, the reader chosen by the file's extension; a file's channels listed.

The table reader is imported with this module; the other formats' modules (zip, logging, h5py's,
LabVIEW's and MATLAB's parsers) are imported when a file of theirs is first read: importing them
all costs a fresh ``shaketable estimate`` of a CSV about 60 ms of its 0.4 s start-up budget
(issue 16), for formats it does not read. :data:`FORMATS` names each one's module in one place.
"""

from __future__ import annotations

import importlib
import inspect
from collections.abc import Callable, Iterable
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from ..diagnostics import Diagnostic, WarningCode
from ..errors import InputFileError
from ..units import canonical, factor, is_acceleration
from ._channel import Channel
from ._files import check_exists, stamp
from ._messages import quote
from ._table import TableEntry
from .csvfile import list_columns, read_csv

__all__ = ["FORMATS", "READERS", "UNITS", "RAW_UNITS", "Listing", "read_signal", "apply_units", "list_channels",
           "reader"]

TABLE_SUFFIXES = (".csv", ".txt", ".tsv", ".dat")

# suffix -> (module of shaketable.io that reads it, its reader, its channel-table function or None).
FORMATS: dict[str, tuple[str, str, str | None]] = {
    ".npy": ("npyfile", "read_npy", "npy_channels"), ".npz": ("containers", "read_npz", "npz_channels"),
    ".mat": ("matfile", "read_mat", "mat_channels"), ".h5": ("containers", "read_hdf5", "hdf5_channels"),
    ".hdf5": ("containers", "read_hdf5", "hdf5_channels"), ".tdms": ("tdmsfile", "read_tdms", "tdms_channels"),
    ".wav": ("wav", "read_wav", None), ".uff": ("labfiles", "read_uff", "uff_channels"),
    ".unv": ("labfiles", "read_uff", "uff_channels"), ".lvm": ("lvm", "read_lvm", "lvm_channels")}


def reader(name: str) -> Callable[..., Any]:
    """A format's reader or channel-table function, its module imported on first use.

    Parameters
    ----------
    name : str
        A name of :data:`FORMATS` (``read_mat``, ``mat_channels``, ...).

    Returns
    -------
    callable
        The function.
    """
    suffix = next(s for s, (_, *names) in FORMATS.items() if name in names)
    return getattr(_module(suffix), name)


def _module(suffix: str) -> Any:
    """The module of ``shaketable.io`` that reads ``suffix`` files (imported on first use: see this module's text)."""
    return importlib.import_module(f"{__package__}.{FORMATS[suffix][0]}")


class _Reader:
    """A reader of ``READERS`` whose module is imported when it is first called (or its signature asked)."""

    def __init__(self, name: str) -> None:
        self.__name__ = self.__qualname__ = name

    def __call__(self, *args: Any, **kwargs: Any) -> Channel:
        return reader(self.__name__)(*args, **kwargs)

    @property
    def __signature__(self) -> inspect.Signature:
        return inspect.signature(reader(self.__name__))

    def __repr__(self) -> str:
        return f"<reader {self.__name__} (imported on first use)>"


_LAZY_READERS = {name: _Reader(name) for name in dict.fromkeys(r for _, r, _ in FORMATS.values())}
READERS: dict[str, Callable[..., Channel]] = {**dict.fromkeys(TABLE_SUFFIXES, read_csv),
                                              **{s: _LAZY_READERS[r] for s, (_, r, _) in FORMATS.items()}}

# Options only some readers take: the readers that take each, and the formats named when it is refused.
_OPTIONS = {"scale": ({"read_wav"}, "WAV files"),
            "time_column": ({"read_csv", "read_mat", "read_lvm"},
                            "tables (CSV/TSV/text), MATLAB .mat and LabVIEW .lvm files"),
            "skip_rows": ({"read_csv"}, "tables (CSV/TSV/text)")}


def _combined(found: Iterable[Diagnostic]) -> tuple[Diagnostic, ...]:
    """The channels' warnings as one per code: the parts of their messages (``what: part; part``), each once."""
    out: dict[WarningCode, tuple[str, list[str]]] = {}
    for w in found:
        prefix, _, rest = w.message.partition(": ")
        head, parts = out.setdefault(w.code, (prefix, []))
        for piece in (rest.split("; ") if prefix == head else [w.message]):
            if piece not in parts:
                parts.append(piece)
    return tuple(Diagnostic(code, f"{head}: {'; '.join(parts)}") for code, (head, parts) in out.items())


class Listing(list[dict[str, Any]]):
    """The channels of a file (a list of dicts), with ``warnings``.

    ``warnings`` is what listing them found (a file cut short, a library's warning), as
    :class:`~shaketable.diagnostics.Diagnostic` values.

    Parameters
    ----------
    iterable : iterable of dict
        The channels: ``name``, ``fs``, ``samples``, ``unit``.
    """

    warnings: tuple[Diagnostic, ...] = ()


def _unknown(path: Path) -> InputFileError:
    return InputFileError(f"{path}: unknown file type {path.suffix or '(none)'!r}; "
                          f"readable: {', '.join(sorted(READERS))}")


def list_channels(path: str | Path, *, time_column: str | int | None = None, skip_rows: int | None = None) -> Listing:
    """Every channel a file holds.

    Each entry gives name, fs (None when the file gives none), samples (0 for a channel a cut
    took every sample of) and unit; ``.warnings`` on the list says what listing found.

    Parameters
    ----------
    path : str or Path
        A file of a type of :data:`READERS`.
    time_column : str or int, optional
        The time column, variable or channel, as ``read_signal`` takes it: not listed as a channel.
    skip_rows : int, optional
        Tables only, as in ``read_signal``.

    Returns
    -------
    Listing
        One dict per channel (``name``, ``fs``, ``samples``, ``unit``).

    Raises
    ------
    InputFileError
        When the file cannot be read, holds no numeric channel, or changed while it was read.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in READERS:
        check_exists(path)
        raise _unknown(path)
    check_exists(path)
    before = stamp(path)
    out: list[dict[str, Any]] = []
    warnings: tuple[Diagnostic, ...] = ()
    if skip_rows is not None and suffix not in TABLE_SUFFIXES:
        raise InputFileError(f"{path}: --skip-rows (skip_rows) applies to {_OPTIONS['skip_rows'][1]} only, not to "
                             f"{path.suffix} files")
    if suffix in TABLE_SUFFIXES:
        out = list_columns(path, skip_rows=skip_rows, time_column=time_column)  # one parse for every column
    elif suffix == ".wav":
        rate, data, _ = _module(suffix).load(path)
        out = [{"name": f"{path.stem}[{i}]", "fs": rate, "samples": int(data.shape[0]), "unit": "full scale"}
               for i in range(data.shape[1])]
    else:
        table: dict[str, TableEntry] = reader(str(FORMATS[suffix][2]))(path)
        out = [{"name": k, "fs": e.fs, "samples": int(np.size(e.values)), "unit": e.unit} for k, e in table.items()]
        warnings = _combined([w for e in table.values() for w in e.warnings])
    if time_column is not None and suffix not in TABLE_SUFFIXES:
        out = [c for c in out if c["name"] != str(time_column) and not str(c["name"]).endswith(("/" + str(time_column),
                                                                                               "." + str(time_column)))]
    for entry in out:
        entry["unit"] = canonical(entry["unit"]) if isinstance(entry["unit"], str) else entry["unit"]
    if not out:
        raise InputFileError(f"{path}: no numeric channel in the file")
    if stamp(path) != before:
        raise InputFileError(f"{path}: the file changed while it was read (still being written?); list it again "
                             "when it is complete")
    listing = Listing(out)
    listing.warnings = tuple(warnings)
    return listing


UNITS = ("g", "m/s^2", "mm/s^2")
# What a channel may be declared in and still be taken as an acceleration by --unit: the raw
# output of a sensor or converter (volts, counts, full scale) or nothing at all.
RAW_UNITS = {"v", "mv", "uv", "µv", "μv", "kv", "volt", "volts", "counts", "count", "digits", "lsb", "adc", "bits",
             "-", "1", "a.u.", "au", "arb", "%", "%fs", "fs", "full scale", "dimensionless", "none", "n/a"}


def read_signal(path: str | Path, *, column: str | int | None = None, fs: float | None = None,
                scale: float | None = None, time_column: str | int | None = None, unit: str | None = None,
                output_unit: str | None = None, skip_rows: int | None = None) -> Channel:
    """Read one channel from a file, choosing the reader by the file's extension.

    Parameters
    ----------
    path : str or Path
        ``.csv``/``.tsv``/``.txt``/``.dat`` tables, ``.npy``, ``.npz``, ``.mat`` (v4-v7.3),
        ``.h5``/``.hdf5``, ``.tdms``, ``.uff``/``.unv``, ``.lvm`` or ``.wav`` (with ``scale``).
        Only regular files are read (a FIFO or a device is refused before any read).
    column : str or int, optional
        Channel or column name (a unique last part such as ``acc`` finds ``group/acc``) or
        0-based index; default the first signal channel.
    fs : float, optional
        Sampling frequency [Hz]; required when the file gives none.
    scale : float, optional
        WAV only (refused for other formats): digital full scale in physical units.
    time_column : str or int, optional
        Tables, MATLAB and LabVIEW files: the column or variable that holds the time.
    unit : {"g", "m/s^2", "mm/s^2"}, optional
        The unit the samples are in, when the file declares none (or a non-acceleration unit
        such as V, which this overrides with a warning); refused when the file declares another
        acceleration unit. The samples are converted to m/s^2 (SI) unless ``output_unit`` is given.
    output_unit : {"g", "m/s^2", "mm/s^2"}, optional
        The unit of the values returned (and so of every number computed from them); default
        the file's unit (m/s^2 when ``unit`` is given).
    skip_rows : int, optional
        Tables only: lines to skip before the header (a preamble is otherwise found automatically).

    Returns
    -------
    Channel
        ``unit_str`` is the unit of ``values``; ``warnings`` what reading found.

    Raises
    ------
    MissingFileError
        When the file does not exist.
    InputFileError
        When the file cannot be read as its type, an option does not apply to it, a unit is
        refused, or the file changed while it was read.
    """
    path = Path(path)
    read = READERS.get(path.suffix.lower())
    if read is None:
        check_exists(path)
        raise _unknown(path)
    check_exists(path)
    for name, value in (("unit", unit), ("output_unit", output_unit)):
        if value is not None and (not isinstance(value, str) or canonical(value) not in UNITS):
            raise InputFileError(f"{name}={value!r} is not known; use one of {', '.join(UNITS)}")
    before = stamp(path)
    channel = _read(read, path, column=column, fs=fs, scale=scale, time_column=time_column, skip_rows=skip_rows)
    if stamp(path) != before:
        raise InputFileError(f"{path}: the file changed while it was read (still being written?); read it again "
                             "when it is complete")
    return apply_units(channel, unit=unit, output_unit=output_unit)


def apply_units(channel: Channel, *, unit: str | None = None, output_unit: str | None = None) -> Channel:
    """The channel in the unit asked for; see :func:`read_signal` for the rules.

    Parameters
    ----------
    channel : Channel
        A channel as read.
    unit : {"g", "m/s^2", "mm/s^2"}, optional
        The unit its samples are in, when the file declares none (see :func:`read_signal`).
    output_unit : {"g", "m/s^2", "mm/s^2"}, optional
        The unit of the values returned.

    Returns
    -------
    Channel
        ``channel`` itself when nothing changes, else a copy in ``output_unit`` with the warnings that say so.

    Raises
    ------
    InputFileError
        When ``unit`` contradicts the file, or the samples cannot be reported in ``output_unit``.
    """
    declared = canonical(channel.unit_str)
    warnings = list(channel.warnings)
    name = quote(channel.name)
    if unit is not None and canonical(unit) == declared:
        unit = None  # the file says the same: nothing to assume or convert
    if unit is not None:
        unit = canonical(unit)
        if declared and not is_acceleration(declared) and declared.lower() not in RAW_UNITS:
            raise InputFileError(
                f"{channel.source}: channel {name} is declared in {declared!r} in the file, which is not an "
                f"acceleration, nor a voltage or count a sensor's scale turns into one: "
                f"--unit {unit} cannot make it one"
            )
        if is_acceleration(declared) and declared != unit:
            raise InputFileError(
                f"{channel.source}: channel {name} is declared in {declared} in the file; --unit {unit} contradicts "
                f"it (leave --unit out, or give --output-unit {unit} to report in {unit})"
            )
        if declared and declared != unit:
            warnings.append(Diagnostic(WarningCode.UNIT_ASSUMED, f"channel {name} is declared in {declared!r} in the "
                                       f"file; its samples are taken as {unit}, as --unit says"))
        source = unit
        target = canonical(output_unit) if output_unit is not None else "m/s^2"
    else:
        source = declared
        target = canonical(output_unit) if output_unit is not None else declared
    if output_unit is not None and not is_acceleration(source):
        what = f"in {source!r}" if source else "without a unit"
        raise InputFileError(
            f"{channel.source}: channel {name} is {what}: it cannot be reported in {target}; say what unit its "
            "samples are in with --unit (g, m/s^2 or mm/s^2)"
        )
    values = channel.values
    if source != target:
        k = factor(source, target)
        with np.errstate(over="ignore"):
            values = values * k
        if not np.isfinite(values).all():
            raise InputFileError(f"{channel.source}: channel {name} overflows when converted from {source} to {target}")
        if output_unit is None:  # asked for by --unit alone: say what was done
            warnings.append(Diagnostic(WarningCode.UNIT_CONVERTED, f"channel {name}: samples in {source} converted "
                                       f"to {target} (x {k:.6g})"))
    if values is channel.values and target == channel.unit_str and len(warnings) == len(channel.warnings):
        return channel
    return replace(channel, values=values, unit_str=target, warnings=tuple(warnings))


def _read(read: Callable[..., Channel], path: Path, *, column: str | int | None, fs: float | None,
          **options: Any) -> Channel:
    """``read(path, ...)`` with the options its format takes; an option given to another format is refused."""
    given = {}
    for name, value in options.items():
        takers, formats = _OPTIONS[name]
        if read.__name__ in takers:
            if value is not None or name == "scale":  # a WAV reader refuses a missing scale itself
                given[name] = value
        elif value is not None:
            flag = "--" + name.replace("_", "-")
            raise InputFileError(f"{path}: {flag} ({name}) applies to {formats} only, not to {path.suffix} files")
    return read(path, column=column, fs=fs, **given)
