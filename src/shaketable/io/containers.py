"""Readers for container formats: NumPy ``.npz``, MATLAB ``.mat``, HDF5 and NI TDMS.

Each format has one ``*_channels(path)`` function giving every channel as
name -> (samples, fs or None, unit); :func:`from_channels` picks one (by name or
0-based index, default the first) and makes the :class:`Channel`, and
``list_channels`` lists the same table. None unpickles anything.
"""

from __future__ import annotations

import math
import zipfile
from pathlib import Path

import numpy as np

from .. import _validate
from ..errors import InputFileError
from ._channel import Channel


def _pick(channels: dict, column, path: Path) -> str:
    """The name of the chosen channel among ``channels`` (name -> array)."""
    names = list(channels)
    if not names:
        raise InputFileError(f"{path}: no numeric channel in the file")
    if column is None:
        return names[0]
    if str(column) in channels:
        return str(column)
    if isinstance(column, float) and not column.is_integer():
        raise InputFileError(f"{path}: channel index {column!r} is not a whole number")
    try:
        index = int(column)
    except (TypeError, ValueError):
        raise InputFileError(f"{path}: no channel named {column!r}; the channels are {', '.join(map(repr, names))}") from None
    if not 0 <= index < len(names):
        raise InputFileError(f"{path}: channel index {index} is out of range; the file has channels 0..{len(names) - 1}")
    return names[index]


def _numeric_1d(value) -> np.ndarray | None:
    array = np.asarray(value)
    if array.dtype.kind not in "fiu" or array.size < 2:
        return None
    array = np.squeeze(array)
    return array.astype(np.float64) if array.ndim == 1 else None


def _columns(name: str, value) -> list[tuple[str, np.ndarray]]:
    """The channels one stored array holds: itself if 1-D, its columns ``name[j]`` if a 2-D matrix
    (the longer axis being time), nothing otherwise."""
    one = _numeric_1d(value)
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


def stored_fs(value, path: Path, where: str):
    """A sampling frequency stored in a file, as a float (None if absent)."""
    if value is None:
        return None
    try:
        fs = float(np.asarray(value).ravel()[0]) if np.size(value) == 1 else math.nan
    except (TypeError, ValueError):
        fs = math.nan
    if not (math.isfinite(fs) and fs > 0):
        raise InputFileError(f"{path}: {where} fs={value!r} is not a sampling frequency (a number > 0)")
    return fs


def from_channels(channels: dict, column, fs, path: Path) -> Channel:
    """The chosen channel of a name -> (samples, fs, unit) table; a given ``fs`` overrides the file's."""
    name = _pick(channels, column, path)
    array, file_fs, unit = channels[name]
    return _channel(array, fs if fs is not None else file_fs, name, path, unit)


def _channel(array, fs, name, path: Path, unit="") -> Channel:
    if fs is None:
        raise InputFileError(f"{path}: channel '{name}' carries no sampling; give the sampling frequency (fs)")
    fs = _validate.positive_float(fs, "fs", "Hz") if not isinstance(fs, str) else stored_fs(fs, path, f"channel '{name}'")
    if isinstance(unit, bytes):
        unit = unit.decode("utf-8", "replace")
    if not np.isfinite(array).all():
        k = int(np.flatnonzero(~np.isfinite(array))[0])
        raise InputFileError(f"{path}: channel '{name}' holds {array[k]} at sample {k}; all samples must be finite")
    return Channel(values=array, fs=fs, name=name, source=str(path), unit_str=str(unit))


def npz_channels(path: Path) -> dict:
    """Arrays of a ``.npz`` archive; a scalar ``fs`` entry gives the sampling."""
    try:
        with np.load(path, allow_pickle=False) as archive:
            fs = stored_fs(archive["fs"], path, "entry") if "fs" in archive.files else None
            return {n: (a, fs, "") for k in archive.files if k != "fs" for n, a in _columns(k, archive[k])}
    except (ValueError, OSError, EOFError, zipfile.BadZipFile) as exc:
        raise InputFileError(f"{path}: not a readable .npz archive ({exc})") from None


def read_npz(path, *, column=None, fs=None) -> Channel:
    """A 1-D numeric array of a ``.npz`` archive (``fs`` given, or a scalar ``fs`` entry)."""
    path = Path(path)
    return from_channels(npz_channels(path), column, fs, path)


def mat_channels(path: Path) -> dict:
    """Numeric vectors of a MATLAB file (v4-v7 by scipy.io, v7.3 by h5py); a scalar ``fs`` gives the sampling."""
    import h5py
    import scipy.io

    try:
        data = scipy.io.loadmat(path)
    except NotImplementedError:  # v7.3 files are HDF5
        return hdf5_channels(path)
    except (ValueError, OSError, TypeError) as exc:
        if h5py.is_hdf5(path):
            return hdf5_channels(path)
        raise InputFileError(f"{path}: not a readable MATLAB file ({exc})") from None
    fs = stored_fs(data["fs"], path, "variable") if "fs" in data else None
    return {n: (a, fs, "") for k, v in data.items() if not k.startswith("__") and k != "fs" for n, a in _columns(k, v)}


def read_mat(path, *, column=None, fs=None) -> Channel:
    """A numeric vector of a ``.mat`` file; ``fs`` from the call or a scalar ``fs`` variable."""
    path = Path(path)
    return from_channels(mat_channels(path), column, fs, path)


def hdf5_channels(path: Path) -> dict:
    """Numeric datasets of an HDF5 file; fs from the dataset's ``fs`` attribute, else the file's
    (or a 1x1 ``fs`` dataset, as MATLAB v7.3 stores it); unit from a ``unit`` attribute."""
    import h5py

    try:
        with h5py.File(path, "r") as f:
            found, scalars = [], {}

            def visit(name, obj):
                if isinstance(obj, h5py.Dataset) and obj.dtype.kind in "fiu":
                    value = obj[()]
                    if np.size(value) == 1:
                        scalars[name] = value
                        return
                    unit = obj.attrs.get("unit", "")
                    unit = unit.decode("utf-8", "replace") if isinstance(unit, bytes) else str(unit)
                    fs = stored_fs(obj.attrs.get("fs"), path, f"dataset '{name}' attribute")
                    found.extend((channel, array, fs, unit) for channel, array in _columns(name, value))

            f.visititems(visit)
            file_fs = stored_fs(f.attrs.get("fs"), path, "file attribute")
            if file_fs is None and "fs" in scalars:
                file_fs = stored_fs(scalars["fs"], path, "dataset")
    except OSError as exc:
        raise InputFileError(f"{path}: not a readable HDF5 file ({exc})") from None
    return {name: (array, fs if fs is not None else file_fs, unit) for name, array, fs, unit in found}


def read_hdf5(path, *, column=None, fs=None) -> Channel:
    """A 1-D dataset of an HDF5 file; ``fs`` and ``unit`` from its attributes (or the file's ``fs``)."""
    path = Path(path)
    return from_channels(hdf5_channels(path), column, fs, path)


def tdms_channels(path: Path) -> dict:
    """Channels of a TDMS file as 'group/channel' -> (data, fs from wf_increment, unit_string)."""
    from nptdms import TdmsFile

    try:
        tdms = TdmsFile.read(path)
    except Exception as exc:  # npTDMS raises several types on corrupt files
        raise InputFileError(f"{path}: not a readable TDMS file ({type(exc).__name__}: {exc})") from None
    channels = {}
    for group in tdms.groups():
        for ch in group.channels():
            array = _numeric_1d(ch[:])
            if array is None:
                continue
            increment = ch.properties.get("wf_increment")
            fs = 1.0 / float(increment) if increment else None
            channels[f"{group.name}/{ch.name}"] = (array, fs, ch.properties.get("unit_string", ""))
    return channels


def read_tdms(path, *, column=None, fs=None) -> Channel:
    """A channel of a TDMS file (``group/channel`` or index); fs from ``wf_increment``, unit from ``unit_string``."""
    path = Path(path)
    return from_channels(tdms_channels(path), column, fs, path)
