"""Readers for container formats.

NumPy ``.npz`` and HDF5 here, MATLAB ``.mat`` in :mod:`.matfile`, NI TDMS in :mod:`.tdmsfile` (both importable from here
too), and what they share.

Each format has one ``*_channels(path)`` function giving every channel as
name -> (samples, fs or None, unit[, warnings[, t0]]); :func:`from_channels` picks one (by
name, by the unique last part of a name such as ``acc`` for ``group/acc`` or ``rec.acc``,
or by 0-based index; default the first) and makes the :class:`Channel`, and
``list_channels`` lists the same table. None unpickles anything.
"""

from __future__ import annotations

import errno
import lzma
import struct
import zipfile
import zlib
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import InputFileError
from ._capture import library_messages, reader_warning
from ._channel import Channel
from ._hdf5guard import heap_problem, superblock_problem
from ._messages import quote, reason
from ._table import TableEntry, from_channels, matrix_columns, stored_fs
from .npyfile import NPY_ERRORS, check_declared_size, npy_reason

if TYPE_CHECKING:
    from collections.abc import Iterator

    import h5py

# What reading a zip member raises on a corrupt archive besides BadZipFile (a ValueError would
# come from numpy's .npy header): zlib.error, lzma.LZMAError and OSError (bzip2) from the
# decompressors, NotImplementedError for a compression method, zip version or flag zipfile
# does not support, RuntimeError for an encrypted member, EOFError, struct.error.
_ZIP_ERRORS = (zipfile.BadZipFile, zlib.error, lzma.LZMAError, NotImplementedError, RuntimeError, EOFError,
               struct.error)


# The most a member can inflate to: deflate's ratio is below 1032; bzip2 and LZMA go higher.
_MAX_RATIO = {zipfile.ZIP_STORED: 1, zipfile.ZIP_DEFLATED: 1100}


def _member_bytes(info: zipfile.ZipInfo, archive_size: int) -> int:
    """The most bytes a zip member can hold: its declared size, bounded by what its stored bytes inflate to."""
    stored = min(info.compress_size, archive_size)
    return min(info.file_size, stored * _MAX_RATIO.get(info.compress_type, 100_000))


def npz_channels(path: Path) -> dict[str, TableEntry]:
    """Arrays of a ``.npz`` archive; a scalar ``fs`` entry gives the sampling.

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
    try:
        archive = np.load(path, allow_pickle=False)
    except NPY_ERRORS + _ZIP_ERRORS as exc:
        raise InputFileError(f"{path}: not a readable .npz archive ({npy_reason(exc)})") from None
    if not isinstance(archive, np.lib.npyio.NpzFile):
        raise InputFileError(f"{path}: not a .npz archive (it holds one .npy array)")
    try:
        with archive:
            size = path.stat().st_size
            members = archive.zip
            assert members is not None  # numpy sets it to None only on close
            for info in members.infolist():  # before numpy allocates what a header declares
                key = info.filename[:-4] if info.filename.endswith(".npy") else info.filename
                try:
                    with members.open(info) as member:
                        check_declared_size(member, _member_bytes(info, size), f"{path}: entry {quote(key)}")
                except OSError as exc:
                    if exc.errno != errno.EINVAL:
                        raise
                    raise InputFileError(f"{path}: not a readable .npz archive (entry {quote(key)} is at an "
                                         "invalid offset)") from None
            fs = stored_fs(archive["fs"], path, "entry") if "fs" in archive.files else None
            return {n: TableEntry(a, fs, "") for k in archive.files if k != "fs"
                    for n, a in matrix_columns(k, archive[k])}
    except InputFileError:
        raise
    except NPY_ERRORS + _ZIP_ERRORS as exc:
        raise InputFileError(f"{path}: not a readable .npz archive ({npy_reason(exc)})") from None


def read_npz(path: str | Path, *, column: str | int | None = None, fs: float | None = None) -> Channel:
    """A 1-D numeric array of a ``.npz`` archive (``fs`` given, or a scalar ``fs`` entry).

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
    return from_channels(npz_channels(path), column, fs, path)


# h5py turns the HDF5 library's error stack into builtin exceptions (h5py._errors): on a corrupt
# file opening or reading an object raises any of these.
_H5_ERRORS = (OSError, RuntimeError, KeyError, ValueError, TypeError, IndexError, NotImplementedError)
# A dataset is not read when it declares more bytes than this and more than its stored bytes can
# hold (compressed at most this ratio): HDF5 fills unwritten space with the fill value, so a
# corrupt shape would fill terabytes.
MIN_DATASET_LIMIT = 1 << 24
MAX_STORAGE_RATIO = 1100


def _h5(path: Path, what: str, call: Callable[..., Any], *args: Any) -> Any:
    """``call(*args)``, an h5py call on the file, with its errors as InputFileError."""
    try:
        return call(*args)
    except _H5_ERRORS as exc:
        raise InputFileError(f"{path}: not a readable HDF5 file ({what}: {reason(exc)})") from None


class _Heaps:
    """Whether variable-length data may be read from a file (checked once, when first needed)."""

    def __init__(self, path: Path) -> None:
        self.path, self.checked = path, False

    def require(self, where: str) -> None:
        if not self.checked:
            problem = heap_problem(self.path)
            if problem:
                raise InputFileError(f"{self.path}: corrupt HDF5 file: {problem} (reading {where})")
            self.checked = True


def _h5_attr(obj: Any, key: str, path: Path, where: str, heaps: _Heaps) -> Any:
    """Attribute ``key`` of an h5py object (None if absent)."""
    if not _h5(path, f"{where} attributes", obj.attrs.__contains__, key):
        return None
    attr = _h5(path, f"{where} attribute {key!r}", obj.attrs.get_id, key)
    dtype = _h5(path, f"{where} attribute {key!r}", lambda: attr.dtype)
    if dtype.hasobject:  # variable-length data: stored in a global heap
        heaps.require(f"{where} attribute {key!r}")
    return _h5(path, f"{where} attribute {key!r}", obj.attrs.__getitem__, key)


def _h5_read(obj: Any, name: str, path: Path) -> np.ndarray:
    """The data of a numeric dataset, refusing a declared size its storage cannot hold."""
    nbytes = int(np.prod(obj.shape, dtype=object)) * obj.dtype.itemsize if obj.shape is not None else 0
    if nbytes > MIN_DATASET_LIMIT:
        stored = _h5(path, f"dataset {quote(name)}", obj.id.get_storage_size)
        if nbytes > stored * MAX_STORAGE_RATIO:
            raise InputFileError(f"{path}: dataset {quote(name)} declares shape {obj.shape} ({nbytes} bytes) "
                                 f"but stores {stored} bytes")
    return _h5(path, f"dataset {quote(name)}", obj.__getitem__, ())


def h5_open(path: Path) -> h5py.File:
    """The h5py File of ``path``, after the superblock check (a file HDF5 would misread is refused first).

    Parameters
    ----------
    path : Path
        The file.

    Returns
    -------
    h5py.File
        The open file (the caller closes it).

    Raises
    ------
    InputFileError
        When the superblock is corrupt or h5py cannot open the file.
    """
    import h5py

    problem = superblock_problem(path)
    if problem:
        raise InputFileError(f"{path}: not a readable HDF5 file ({problem})")
    try:
        return h5py.File(path, "r")
    except _H5_ERRORS as exc:
        raise InputFileError(f"{path}: not a readable HDF5 file ({reason(exc)})") from None


def h5_numeric(f: h5py.File, path: Path) -> Iterator[tuple[str, h5py.Dataset, np.ndarray]]:
    """(name, dataset, data) of every numeric dataset of an open file, in the order h5py visits them.

    Parameters
    ----------
    f : h5py.File
        An open file.
    path : Path
        The file (for messages).

    Yields
    ------
    tuple of (str, h5py.Dataset, numpy.ndarray)
        Name, dataset and data of each numeric dataset.

    Raises
    ------
    InputFileError
        When h5py cannot read an object, or a dataset declares more bytes than it stores.
    """
    import h5py

    names: list[str | bytes] = []
    _h5(path, "walking its groups", f.visit, names.append)
    for key in names:
        # h5py gives a link name that is not UTF-8 as bytes: open it by those, name it in text
        name = key.decode("utf-8", "replace") if isinstance(key, bytes) else key
        obj = _h5(path, f"object {quote(name)}", f.__getitem__, key)
        if not isinstance(obj, h5py.Dataset):
            continue
        dtype = _h5(path, f"dataset {quote(name)}", lambda: obj.dtype)
        if dtype.kind in "fiu":
            yield name, obj, _h5_read(obj, name, path)


def h5_text_attr(obj: Any, key: str, path: Path, where: str, heaps: _Heaps) -> str | None:
    """A text attribute (bytes decoded as UTF-8), None if absent.

    Parameters
    ----------
    obj : h5py.File or h5py.Dataset
        What holds the attribute.
    key : str
        The attribute's name.
    path : Path
        The file (for messages).
    where : str
        What ``obj`` is (for messages).
    heaps : _Heaps
        Whether the file's global heaps may be read (checked once).

    Returns
    -------
    str or None
        The text.

    Raises
    ------
    InputFileError
        When h5py cannot read the attribute or the heap it is stored in is corrupt.
    """
    value = _h5_attr(obj, key, path, where, heaps)
    if value is None:
        return None
    return value.decode("utf-8", "replace") if isinstance(value, bytes) else str(value)


def hdf5_channels(path: Path) -> dict[str, TableEntry]:
    """Numeric datasets of an HDF5 file.

    fs from the dataset's ``fs`` attribute, else the file's (or a 1x1 ``fs`` dataset, as MATLAB
    v7.3 stores it); unit from a ``unit`` attribute. What h5py warns while reading is one
    READER_WARNING on every channel.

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
    f = h5_open(path)
    heaps = _Heaps(path)
    with f, library_messages("h5py") as said:
        found: list[tuple[str, np.ndarray, float | None, str]] = []
        scalars: dict[str, np.ndarray] = {}
        for name, obj, value in h5_numeric(f, path):
            if np.size(value) == 1:
                scalars[name] = value
                continue
            where = f"dataset {quote(name)}"
            unit = h5_text_attr(obj, "unit", path, where, heaps) or ""
            fs = stored_fs(_h5_attr(obj, "fs", path, where, heaps), path, f"{where} attribute")
            found.extend((channel, array, fs, unit) for channel, array in matrix_columns(name, value))
        file_fs = stored_fs(_h5_attr(f, "fs", path, "the file", heaps), path, "file attribute")
        if file_fs is None and "fs" in scalars:
            file_fs = stored_fs(scalars["fs"], path, "dataset")
    warnings = reader_warning("h5py", said)
    return {name: TableEntry(array, fs if fs is not None else file_fs, unit, warnings)
            for name, array, fs, unit in found}


def read_hdf5(path: str | Path, *, column: str | int | None = None, fs: float | None = None) -> Channel:
    """A 1-D dataset of an HDF5 file; ``fs`` and ``unit`` from its attributes (or the file's ``fs``).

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
    return from_channels(hdf5_channels(path), column, fs, path)
