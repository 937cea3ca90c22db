"""Readers: every format gives a :class:`Channel` (samples, fs, name)."""

from __future__ import annotations

from pathlib import Path

from ..errors import InputFileError, MissingFileError
import numpy as np

from ..units import canonical, factor, is_acceleration
from ._channel import Channel
from ._messages import quote
from .csvfile import read_csv

__all__ = ["Channel", "read_signal", "read_csv", "read_npy", "read_npz", "read_mat", "read_hdf5", "read_tdms",
           "read_wav", "read_uff", "read_lvm", "READERS", "list_channels"]

# The other formats' readers, each imported on first use (``from shaketable.io import read_mat`` too): their
# modules (zip, logging, LabVIEW's and MATLAB's parsers) cost a table's read about 15 ms it does not need.
_LAZY = {"read_npy": "npyfile", "read_npz": "containers", "read_mat": "containers", "read_hdf5": "containers",
         "read_tdms": "containers", "read_wav": "wav", "read_uff": "labfiles", "read_lvm": "labfiles"}


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        value = getattr(importlib.import_module(f"{__name__}.{_LAZY[name]}"), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


class _Reader:
    """A reader of ``READERS`` whose module is imported when it is first called (or its signature asked)."""

    def __init__(self, name: str):
        self.__name__ = self.__qualname__ = name

    def __call__(self, *args, **kwargs):
        return __getattr__(self.__name__)(*args, **kwargs)

    @property
    def __signature__(self):
        import inspect

        return inspect.signature(__getattr__(self.__name__))

    def __repr__(self) -> str:
        return f"<reader {self.__name__} (imported on first use)>"


_npy, _npz, _mat, _h5, _tdms, _wav, _uff, _lvm = map(_Reader, ("read_npy", "read_npz", "read_mat", "read_hdf5",
                                                               "read_tdms", "read_wav", "read_uff", "read_lvm"))
READERS = {".csv": read_csv, ".txt": read_csv, ".tsv": read_csv, ".dat": read_csv, ".npy": _npy, ".npz": _npz,
           ".mat": _mat, ".h5": _h5, ".hdf5": _h5, ".tdms": _tdms, ".wav": _wav, ".uff": _uff, ".unv": _uff,
           ".lvm": _lvm}


def check_exists(path: Path) -> None:
    """Refuse, before any read, what is not a regular file: missing, a directory, a FIFO, a device, a socket
    (reading those could hang or never end)."""
    import os
    import stat

    if not path.exists():
        if path.is_symlink():
            raise MissingFileError(f"{path}: a broken or looping symbolic link")
        raise MissingFileError(f"{path}: no such file")
    if path.is_dir():
        raise InputFileError(f"{path}: is a directory, not a file")
    try:
        mode = os.stat(path).st_mode
    except OSError as exc:
        raise InputFileError(f"{path}: cannot be read ({exc.strerror})") from None
    if not stat.S_ISREG(mode):
        kind = ("a FIFO (named pipe)" if stat.S_ISFIFO(mode) else "a socket" if stat.S_ISSOCK(mode)
                else "a character device" if stat.S_ISCHR(mode) else "a block device" if stat.S_ISBLK(mode)
                else "not a regular file")
        raise InputFileError(f"{path}: is {kind}, not a regular file; only regular files are read")


def _channel_tables() -> dict:
    from . import containers, labfiles

    return {".npz": containers.npz_channels, ".mat": containers.mat_channels, ".h5": containers.hdf5_channels,
            ".hdf5": containers.hdf5_channels, ".tdms": containers.tdms_channels, ".uff": labfiles.uff_channels,
            ".unv": labfiles.uff_channels, ".lvm": labfiles.lvm_channels}


def _combined(found) -> tuple:
    """The channels' warnings as one per code: the parts of their messages (``what: part; part``), each once."""
    from ..diagnostics import Diagnostic

    out = {}
    for w in found:
        prefix, _, rest = w.message.partition(": ")
        head, parts = out.setdefault(w.code, (prefix, []))
        for piece in (rest.split("; ") if prefix == head else [w.message]):
            if piece not in parts:
                parts.append(piece)
    return tuple(Diagnostic(code, f"{head}: {'; '.join(parts)}") for code, (head, parts) in out.items())


class Listing(list):
    """The channels of a file (a list of dicts), with ``warnings``: what listing them found (a file
    cut short, a library's warning), as :class:`~shaketable.diagnostics.Diagnostic` values."""

    warnings: tuple = ()


def list_channels(path, *, time_column=None, skip_rows=None) -> Listing:
    """Every channel a file holds: name, fs (None when the file gives none), samples (0 for a channel
    a cut took every sample of) and unit; ``.warnings`` on the list says what listing found.

    ``time_column`` (the time column, variable or channel, as ``read_signal`` takes it) is not
    listed as a channel; ``skip_rows`` is for tables, as in ``read_signal``.
    """
    from . import csvfile

    tables = _channel_tables()
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in READERS:
        check_exists(path)
        raise InputFileError(
            f"{path}: unknown file type {path.suffix or '(none)'!r}; readable: {', '.join(sorted(READERS))}"
        )
    check_exists(path)
    before = _stamp(path)
    out, warnings = [], ()
    if skip_rows is not None and suffix not in (".csv", ".txt", ".tsv", ".dat"):
        raise InputFileError(f"{path}: --skip-rows (skip_rows) applies to {_OPTIONS['skip_rows']} only, not to "
                             f"{path.suffix} files")
    if suffix in (".csv", ".txt", ".tsv", ".dat"):
        out = csvfile.list_columns(path, skip_rows=skip_rows, time_column=time_column)  # one parse for every column
    elif suffix == ".npy":
        from .npyfile import npy_channels

        out = [{"name": k, "fs": None, "samples": int(a.size), "unit": ""} for k, (a, *_) in npy_channels(path).items()]
    elif suffix in tables:
        table = tables[suffix](path)
        out = [{"name": k, "fs": fs, "samples": int(np.size(a)), "unit": unit} for k, (a, fs, unit, *_) in table.items()]
        warnings = _combined([w for _, _, _, *rest in table.values() for w in (rest[0] if rest else ())])
    elif suffix == ".wav":
        from . import wav

        rate, data, _ = wav.load(path)
        out = [{"name": f"{path.stem}[{i}]", "fs": rate, "samples": int(data.shape[0]), "unit": "full scale"}
               for i in range(data.shape[1])]
    if time_column is not None and suffix not in (".csv", ".txt", ".tsv", ".dat"):
        out = [c for c in out if c["name"] != str(time_column) and not str(c["name"]).endswith(("/" + str(time_column),
                                                                                               "." + str(time_column)))]
    for entry in out:
        entry["unit"] = canonical(entry["unit"]) if isinstance(entry["unit"], str) else entry["unit"]
    if not out:
        raise InputFileError(f"{path}: no numeric channel in the file")
    if _stamp(path) != before:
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


def read_signal(path, *, column=None, fs=None, scale=None, time_column=None, unit=None, output_unit=None,
                skip_rows=None) -> Channel:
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
    """
    path = Path(path)
    reader = READERS.get(path.suffix.lower())
    if reader is None:
        check_exists(path)
        raise InputFileError(
            f"{path}: unknown file type {path.suffix or '(none)'!r}; readable: {', '.join(sorted(READERS))}"
        )
    check_exists(path)
    for name, value in (("unit", unit), ("output_unit", output_unit)):
        if value is not None and (not isinstance(value, str) or canonical(value) not in UNITS):
            raise InputFileError(f"{name}={value!r} is not known; use one of {', '.join(UNITS)}")
    before = _stamp(path)
    channel = _read(reader, path, column=column, fs=fs, scale=scale, time_column=time_column, skip_rows=skip_rows)
    if _stamp(path) != before:
        raise InputFileError(f"{path}: the file changed while it was read (still being written?); read it again "
                             "when it is complete")
    return apply_units(channel, unit=unit, output_unit=output_unit)


def apply_units(channel: Channel, *, unit=None, output_unit=None) -> Channel:
    """The channel in the unit asked for; see :func:`read_signal` for the rules."""
    from dataclasses import replace

    from ..diagnostics import Diagnostic, WarningCode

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
                f"acceleration, nor a voltage or count a sensor's scale turns into one: --unit {unit} cannot make it one"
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


def _stamp(path: Path):
    """What tells that a file changed: size and modification time (ns)."""
    import os

    try:
        st = os.stat(path)
    except OSError:
        return None
    return st.st_size, st.st_mtime_ns


# Options only some readers take, with the formats that take them (named when refused).
_OPTIONS = {"scale": "WAV files", "time_column": "tables (CSV/TSV/text), MATLAB .mat and LabVIEW .lvm files",
            "skip_rows": "tables (CSV/TSV/text)"}


def _read(reader, path, *, column, fs, **options) -> Channel:
    import inspect

    accepted = inspect.signature(reader).parameters
    given = {}
    for name, value in options.items():
        if name in accepted:
            if value is not None or name == "scale":  # a WAV reader refuses a missing scale itself
                given[name] = value
        elif value is not None:
            flag = "--" + name.replace("_", "-")
            raise InputFileError(f"{path}: {flag} ({name}) applies to {_OPTIONS[name]} only, not to "
                                 f"{path.suffix} files")
    return reader(path, column=column, fs=fs, **given)
