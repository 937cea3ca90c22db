"""Readers: every format gives a :class:`Channel` (samples, fs, name)."""

from __future__ import annotations

from pathlib import Path

from ..errors import InputFileError, MissingFileError
from ._channel import Channel
from .containers import read_hdf5, read_mat, read_npz, read_tdms
from .csvfile import read_csv
from .labfiles import read_lvm, read_uff
from .npyfile import read_npy
from .wav import read_wav

__all__ = ["Channel", "read_signal", "read_csv", "read_npy", "read_npz", "read_mat", "read_hdf5", "read_tdms",
           "read_wav", "read_uff", "read_lvm", "READERS", "list_channels"]

READERS = {".csv": read_csv, ".txt": read_csv, ".tsv": read_csv, ".dat": read_csv, ".npy": read_npy, ".npz": read_npz, ".mat": read_mat,
           ".h5": read_hdf5, ".hdf5": read_hdf5, ".tdms": read_tdms, ".wav": read_wav, ".uff": read_uff,
           ".unv": read_uff, ".lvm": read_lvm}


def check_exists(path: Path) -> None:
    if not path.exists():
        if path.is_symlink():
            raise MissingFileError(f"{path}: a broken or looping symbolic link")
        raise MissingFileError(f"{path}: no such file")
    if path.is_dir():
        raise InputFileError(f"{path}: is a directory, not a file")


def _channel_tables() -> dict:
    from . import containers, labfiles

    return {".npz": containers.npz_channels, ".mat": containers.mat_channels, ".h5": containers.hdf5_channels,
            ".hdf5": containers.hdf5_channels, ".tdms": containers.tdms_channels, ".uff": labfiles.uff_channels,
            ".unv": labfiles.uff_channels, ".lvm": labfiles.lvm_channels}


def list_channels(path) -> list[dict]:
    """Every channel a file holds: name, fs (None when the file gives none), samples and unit."""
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
    out = []
    if suffix in (".csv", ".txt", ".tsv", ".dat"):
        out = csvfile.list_columns(path)  # one parse for every column
    elif suffix == ".npy":
        ch = read_npy(path, fs=1.0)
        out.append({"name": ch.name, "fs": None, "samples": ch.n_samples, "unit": ""})
    elif suffix in tables:
        table = tables[suffix](path)
        out = [{"name": k, "fs": fs, "samples": int(a.size), "unit": unit} for k, (a, fs, unit) in table.items()]
    elif suffix == ".wav":
        from . import wav

        rate, data = wav.load(path)
        out = [{"name": f"{path.stem}[{i}]", "fs": rate, "samples": int(data.shape[0]), "unit": "full scale"}
               for i in range(data.shape[1])]
    if not out:
        raise InputFileError(f"{path}: no numeric channel in the file")
    if _stamp(path) != before:
        raise InputFileError(f"{path}: the file changed while it was read (still being written?); list it again "
                             "when it is complete")
    return out


STANDARD_GRAVITY = 9.80665  # m/s^2 per g
UNITS = ("g", "m/s^2")


def read_signal(path, *, column=None, fs=None, scale=None, time_column=None, unit=None) -> Channel:
    """Read one channel from a file, choosing the reader by the file's extension.

    Parameters
    ----------
    path : str or Path
        ``.csv`` (header row; a ``time``/``t`` column gives the sampling), ``.npy``, ``.npz``,
        ``.mat`` (v4-v7.3), ``.h5``/``.hdf5``, ``.tdms`` or ``.wav`` (with ``scale``).
    column : str or int, optional
        Column name or 0-based index; default the first non-time column.
    fs : float, optional
        Sampling frequency [Hz]; required when the file gives none.
    scale : float, optional
        WAV only: digital full scale in physical units.
    time_column : str or int, optional
        Tables only: the column that holds the time (default: one named ``time`` or ``t``).
    unit : {"g", "m/s^2"}, optional
        The unit the samples are in; ``"g"`` converts them to m/s^2 (9.80665 m/s^2 per g).
    """
    path = Path(path)
    reader = READERS.get(path.suffix.lower())
    if reader is None:
        check_exists(path)
        raise InputFileError(
            f"{path}: unknown file type {path.suffix or '(none)'!r}; readable: {', '.join(sorted(READERS))}"
        )
    check_exists(path)
    if unit is not None and unit not in UNITS:
        raise InputFileError(f"unit={unit!r} is not known; use one of {', '.join(UNITS)}")
    before = _stamp(path)
    channel = _read(reader, path, column, fs, scale, time_column)
    if _stamp(path) != before:
        raise InputFileError(f"{path}: the file changed while it was read (still being written?); read it again "
                             "when it is complete")
    if unit == "g":
        from dataclasses import replace

        return replace(channel, values=channel.values * STANDARD_GRAVITY, unit_str="m/s^2")
    if unit == "m/s^2":
        from dataclasses import replace

        return replace(channel, unit_str="m/s^2")
    return channel


def _stamp(path: Path):
    """What tells that a file changed: size and modification time (ns)."""
    import os

    try:
        st = os.stat(path)
    except OSError:
        return None
    return st.st_size, st.st_mtime_ns


def _read(reader, path, column, fs, scale, time_column) -> Channel:
    if time_column is not None and reader is not read_csv:
        raise InputFileError(f"{path}: a time column applies to CSV and text tables only")
    if reader is read_wav:
        return read_wav(path, column=column, fs=fs, scale=scale)
    if reader is read_csv:
        return read_csv(path, column=column, fs=fs, time_column=time_column)
    return reader(path, column=column, fs=fs)
