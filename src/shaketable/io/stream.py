"""Records read a chunk at a time.

A channel of a ``.npy``, raw binary, HDF5 or TDMS file that may be larger than memory, or an array held in memory,
behind one interface.

:func:`open_stream` checks the file's declared length against what it holds (a truncated ``.npy``, a raw file
that is not a whole number of samples, a cut TDMS file are refused) and returns a :class:`RecordStream`:
``n``, ``fs``, ``unit``, ``file``, ``channel`` and ``read(start, stop)``, which returns float64 samples and
refuses a sample that is not finite (naming it). A stream pickles as its file name and settings, so a Dask
worker opens the file itself and reads its own byte range or HDF5 hyperslab.

Indexing a stream (``stream[a:b]``, ``stream[indices]``) reads only what is asked for, so the residual checks
of :mod:`shaketable.checks` run on a stream as on an array.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .. import _validate
from ..diagnostics import Diagnostic
from ..errors import InputFileError, InvalidParameterError, InvalidSignalError
from ._channel import Channel
from ._files import check_exists
from ._tdmslayout import segments_end
from .reading import read_signal

if TYPE_CHECKING:
    from numpy.typing import ArrayLike  # numpy.typing costs a fresh CSV estimate a few ms

__all__ = ["RecordStream", "open_stream", "streamable", "RAW_SUFFIXES", "STREAM_SAMPLES"]

STREAM_SAMPLES = 1 << 22  # a streamable file longer than this (32 MB of float64) is estimated a chunk at a time
RAW_SUFFIXES = (".bin", ".raw", ".f32", ".f64")  # (.dat is a text table: raw only with dtype)
_HDF5 = (".h5", ".hdf5")


def streamable(path: str | os.PathLike[str], *, dtype: str | None = None) -> bool:
    """Whether :func:`open_stream` reads ``path`` a chunk at a time (``.npy``, HDF5, TDMS, raw binary).

    Parameters
    ----------
    path : str or PathLike
        The file.
    dtype : str, optional
        A raw binary file's sample type (any file given one is read as raw binary).

    Returns
    -------
    bool
        True when the file is read a chunk at a time.
    """
    suffix = Path(path).suffix.lower()
    return dtype is not None or suffix in (".npy", ".tdms") + _HDF5 + RAW_SUFFIXES


def _finite(values: np.ndarray, offset: int, path: object) -> np.ndarray:
    """``values`` read at sample ``offset`` of ``path``, refused (naming the sample in the file) unless finite."""
    bad = ~np.isfinite(values)
    if bad.any():
        i = int(np.argmax(bad))
        raise InvalidSignalError(f"{path}: sample {offset + i} is {values[i]}; a record must be finite "
                                 "(cut it out with --start/--end, or repair the file)")
    return values


class RecordStream:
    """One channel of a record, read a chunk at a time (:func:`open_stream` builds it).

    Parameters
    ----------
    kind : {"npy", "raw", "hdf5", "tdms", "memory"}
        How the samples are read.
    n : int
        Number of samples.
    fs : float
        Sampling frequency [Hz].
    file : str
        The file ("" for samples in memory).
    channel : str
        The dataset or channel of an HDF5 or TDMS file.
    unit : str
        The samples' unit.
    warnings : tuple of Diagnostic
        What the reader found.
    values : numpy.ndarray, optional
        The samples (``"memory"``), or a memory map of them (``"npy"``, ``"raw"``).
    offset : int
        Byte offset of the first sample in a raw file.
    dtype : str or numpy.dtype, optional
        The sample type of a raw file.
    """

    def __init__(self, kind: str, n: int, fs: float, *, file: str | os.PathLike[str] = "", channel: str = "",
                 unit: str = "",
                 warnings: Iterable[Diagnostic] = (), values: np.ndarray | None = None, offset: int = 0,
                 dtype: Any = None) -> None:
        self.kind, self.n, self.fs = kind, int(n), float(fs)
        self.file, self.channel, self.unit, self.warnings = str(file), str(channel), str(unit), tuple(warnings)
        self._values, self._offset, self._dtype = values, int(offset), dtype
        self._handle: Any = None  # an open HDF5 / TDMS file, kept while the stream is read (never pickled)

    # -- reading -----------------------------------------------------------------------------------------------
    def read(self, start: int, stop: int, *, check: bool = True) -> np.ndarray:
        """Samples ``start .. stop - 1`` as float64 (a copy), refused unless finite.

        Parameters
        ----------
        start, stop : int
            The samples' range (clipped to the record).
        check : bool
            Refuse a sample that is not finite; False: the caller checks, with :meth:`refuse_nonfinite`
            when its own sums are not finite.

        Returns
        -------
        numpy.ndarray
            The samples.

        Raises
        ------
        InvalidSignalError
            When ``check`` and a sample is not finite.
        """
        start, stop = max(0, int(start)), min(self.n, int(stop))
        if stop <= start:
            return np.empty(0)
        if self.kind == "memory":
            assert self._values is not None  # a memory stream holds its samples
            return self._values[start:stop]
        if self.kind in ("npy", "raw"):
            with open(self.file, "rb") as f:
                f.seek(self._offset + start * self._dtype.itemsize)
                out = np.fromfile(f, dtype=self._dtype, count=stop - start)
            if out.size != stop - start:
                raise InvalidSignalError(f"{self.file}: holds fewer samples than its {self.n} (read {start + out.size})"
                                         "; the file changed while it was read")
            out = out.astype(np.float64)
            return _finite(out, start, self.file) if check else out
        if self.kind == "hdf5":
            try:
                values = np.asarray(self._open()[self.channel][start:stop], dtype=np.float64)
            except (OSError, RuntimeError) as exc:  # h5py: a chunk the file does not hold
                raise InputFileError(f"{self.file}: dataset {self.channel!r} cannot be read at samples "
                                     f"{start}..{stop} ({exc}); the file is cut short or damaged") from None
            return _finite(values, start, self.file) if check else values
        values = np.asarray(self._tdms_channel()[start:stop], dtype=np.float64)
        return _finite(values, start, self.file) if check else values

    def refuse_nonfinite(self, values: np.ndarray, start: int) -> None:
        """Raise, naming the sample, if ``values`` (read at ``start`` with ``check=False``) hold one not finite.

        Parameters
        ----------
        values : numpy.ndarray
            Samples read with ``check=False``.
        start : int
            The index of their first sample in the record.

        Raises
        ------
        InvalidSignalError
            When a sample is not finite.
        """
        _finite(values, start, self.file or "the record")

    def close(self) -> None:
        """Close the HDF5 or TDMS file the stream opened (it is opened again if read again)."""
        if self._handle is not None:
            self._handle.close()
            self._handle = None

    def _open(self) -> Any:
        if self._handle is None:
            import h5py

            self._handle = h5py.File(self.file, "r")
        return self._handle

    def _tdms_channel(self) -> Any:
        if self._handle is None:
            from nptdms import TdmsFile

            self._handle = TdmsFile.open(self.file)
        group, name = self.channel.split("/", 1)
        return self._handle[group][name]

    # -- as an array, for the checks ---------------------------------------------------------------------------
    @property
    def size(self) -> int:
        """The number of samples (as an array's ``size``)."""
        return self.n

    def __len__(self) -> int:
        return self.n

    def __getitem__(self, key: slice | ArrayLike) -> np.ndarray:
        """``stream[a:b]`` (step 1) or ``stream[indices]`` (increasing): read only those samples."""
        if isinstance(key, slice):
            start, stop, step = key.indices(self.n)
            if step != 1:
                raise InvalidParameterError("a record stream is read in contiguous slices or by increasing indices")
            return self.read(start, stop)
        k = np.asarray(key, dtype=np.int64)
        if k.ndim != 1 or (k.size and (k[0] < 0 or k[-1] >= self.n or np.any(np.diff(k) <= 0))):
            raise InvalidParameterError("a record stream is indexed by increasing sample indices within the record")
        out = np.empty(k.size)
        breaks = np.flatnonzero(np.diff(k) != 1) + 1  # contiguous runs: one read each
        for a, b in zip(np.r_[0, breaks], np.r_[breaks, k.size]):
            out[a:b] = self.read(int(k[a]), int(k[b - 1]) + 1)
        return out

    def stamp(self) -> str | list[int]:
        """What a journal must agree with to be of this record.

        Returns
        -------
        str or list of int
            A digest of samples held in memory, or the size and modification time (ns) of a file.
        """
        if self._values is not None:
            import hashlib

            # numpy's stubs declare the buffer protocol for Python >= 3.12 only (mypy checks 3.11)
            samples = np.ascontiguousarray(self._values).view(np.uint8)
            return hashlib.blake2b(samples, digest_size=16).hexdigest()  # type: ignore[arg-type]
        info = os.stat(self.file)
        return [info.st_size, info.st_mtime_ns]

    def __getstate__(self) -> dict[str, Any]:
        state = dict(self.__dict__)
        state["_handle"] = None
        return state

    def __enter__(self) -> RecordStream:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        where = self.file or "memory"
        return f"RecordStream({self.kind}, {where}, channel={self.channel!r}, n={self.n}, fs={self.fs:g})"


def open_stream(signal: str | os.PathLike[str] | Channel | ArrayLike, fs: float | None = None, *,
                channel: str | int | None = None, dtype: str | None = None, header_bytes: int = 0) -> RecordStream:
    """A :class:`RecordStream` of ``signal``: a path, a :class:`~shaketable.io.Channel` or an array.

    Parameters
    ----------
    signal : path, Channel or array_like
        ``.npy`` (one-dimensional; give ``fs``), HDF5 (``channel`` names a one-dimensional dataset; ``fs``
        from the dataset's ``fs`` attribute or given), TDMS (``channel`` as ``group/channel``; ``fs`` from
        ``wf_increment`` or given) or raw binary (``dtype`` and ``fs`` required; ``header_bytes`` skipped):
        read a chunk at a time. Any other file is read whole by :func:`shaketable.read_signal`.
    fs : float, optional
        Sampling frequency [Hz].
    channel : str, optional
        The dataset or channel of an HDF5 or TDMS file (default: the file's only one-dimensional one).
    dtype : str, optional
        The sample type of a raw binary file (``float64``, ``<f4``, ``int16`` ...).
    header_bytes : int
        Bytes to skip at the start of a raw binary file.

    Returns
    -------
    RecordStream
        The stream (a context manager: it closes an HDF5 or TDMS file it opened).

    Raises
    ------
    InvalidParameterError, InputFileError, InvalidSignalError
        A bad setting, a file that cannot be read, one whose declared length disagrees with what it holds.
    """
    if isinstance(signal, (str, os.PathLike)):
        path = Path(signal)
        check_exists(path)
        suffix = path.suffix.lower()
        if dtype is not None or suffix in RAW_SUFFIXES:
            return _raw(path, fs, dtype, header_bytes, channel)
        if header_bytes:
            raise InvalidParameterError("header_bytes (--header-bytes) is for a raw binary file (with --dtype)")
        if suffix == ".npy":
            return _npy(path, fs, channel)
        if suffix in _HDF5:
            return _hdf5(path, fs, channel)
        if suffix == ".tdms":
            return _tdms(path, fs, channel)
        signal = read_signal(path, column=channel, fs=fs)
        fs = None
    elif channel is not None:
        raise InvalidParameterError("channel= names a channel of a file; give the file's path as the signal")
    unit = file = name = ""
    warnings = ()
    if isinstance(signal, Channel):
        if fs is not None and not math.isclose(float(fs), signal.fs, rel_tol=1e-9):
            raise InvalidParameterError(f"fs={fs:g} Hz disagrees with the channel's {signal.fs:g} Hz")
        unit, file, name, warnings = signal.unit, signal.source, signal.name, signal.warnings
        fs, signal = signal.fs, signal.values
    if fs is None:
        raise InvalidParameterError("fs is required for an array of samples (give fs=, or pass a Channel or a path)")
    values = _validate.signal_array(signal)
    return RecordStream("memory", values.size, _validate.positive_float(fs, "fs", "Hz"), file=file, channel=name,
                        unit=unit, warnings=warnings, values=values)


def _need_fs(path: Path, fs: float | None, what: str) -> float:
    if fs is None:
        raise InvalidParameterError(f"{path}: {what} holds no sampling rate; give fs= (--fs)")
    return _validate.positive_float(fs, "fs", "Hz")


def _raw(path: Path, fs: float | None, dtype: str | None, header_bytes: int, channel: str | int | None) -> RecordStream:
    if dtype is None or fs is None:
        raise InvalidParameterError(f"{path}: a raw binary file declares neither its sample type nor its rate; "
                                    "give both --dtype (e.g. float64, <f4, int16) and --fs")
    if channel not in (None, 0, "0"):
        raise InvalidParameterError(f"{path}: a raw binary file of one channel has no channel {channel!r}")
    try:
        kind = np.dtype(dtype)
    except TypeError:
        raise InvalidParameterError(f"dtype={dtype!r} is not a sample type; give e.g. float64, <f4, >i2, "
                                    "int16") from None
    if kind.kind not in "fiu" or kind.itemsize > 8:
        raise InvalidParameterError(f"dtype={dtype!r} is not a real numeric sample type (float, int, uint)")
    header = _validate.integer(header_bytes, "header_bytes", minimum=0)
    size = os.path.getsize(path) - header
    if size <= 0:
        raise InvalidSignalError(f"{path}: holds no samples after its {header}-byte header")
    if size % kind.itemsize:
        raise InvalidSignalError(f"{path}: {size} bytes of data is not a whole number of {kind.itemsize}-byte "
                                 f"{kind.name} samples: cut short, or not {kind.name}")
    return RecordStream("raw", size // kind.itemsize, _need_fs(path, fs, "a raw binary file"), file=path,
                        channel="0", offset=header, dtype=kind)


def _npy(path: Path, fs: float | None, channel: str | int | None) -> RecordStream:
    fs = _need_fs(path, fs, "a .npy file")
    if channel not in (None, 0, "0"):
        raise InvalidParameterError(f"{path}: a .npy record of one channel has no channel {channel!r}")
    from numpy.lib import format as npy

    try:
        with open(path, "rb") as f:
            version = npy.read_magic(f)
            read_header = npy.read_array_header_1_0 if version == (1, 0) else npy.read_array_header_2_0
            shape, fortran, dtype = read_header(f)
            offset = f.tell()
    except ValueError as exc:
        raise InputFileError(f"{path}: not a .npy file numpy can read ({exc})") from None
    if len(shape) != 1 or dtype.kind not in "fiu" or dtype.hasobject:
        raise InvalidParameterError(f"{path}: a record read a chunk at a time is a one-dimensional numeric .npy "
                                    f"(this one is {shape}, {dtype})")
    if offset + shape[0] * dtype.itemsize > os.path.getsize(path):
        raise InvalidSignalError(f"{path}: the file holds fewer samples than its header's {shape[0]}: truncated")
    return RecordStream("npy", int(shape[0]), fs, file=path, channel="0", offset=offset, dtype=dtype)


def _hdf5(path: Path, fs: float | None, channel: str | int | None) -> RecordStream:
    import h5py

    try:
        h5 = h5py.File(path, "r")
    except OSError as exc:
        raise InputFileError(f"{path}: not an HDF5 file h5py can open ({exc})") from None
    with h5:
        if channel is None:
            found = []
            h5.visititems(lambda name, obj: found.append(name) if isinstance(obj, h5py.Dataset) and obj.ndim == 1
                          and obj.dtype.kind in "fiu" else None)
            if len(found) != 1:
                raise InvalidParameterError(f"{path}: holds {len(found)} one-dimensional numeric datasets "
                                            f"({', '.join(found[:5])}); name one with channel= (--channel)")
            channel = found[0]
        channel = str(channel)
        if channel not in h5 or not isinstance(h5[channel], h5py.Dataset) or h5[channel].ndim != 1:
            raise InvalidParameterError(f"{path}: no one-dimensional dataset {channel!r}")
        data = h5[channel]
        if data.dtype.kind not in "fiu":
            raise InvalidParameterError(f"{path}: dataset {channel!r} is {data.dtype}, not numeric")
        n = int(data.shape[0])
        if data.chunks is None and data.compression is None:  # contiguous: its bytes must all be in the file
            where = data.id.get_offset()
            if where is not None and where + n * data.dtype.itemsize > os.path.getsize(path):
                raise InvalidSignalError(f"{path}: dataset {channel!r} declares {n} samples the file does not hold: "
                                         "truncated")
        stored = data.attrs.get("fs", None)
        unit = data.attrs.get("unit", "")
    if isinstance(unit, bytes):
        unit = unit.decode("utf-8", "replace")
    if fs is None and stored is not None:
        fs = float(np.asarray(stored).ravel()[0])
    return RecordStream("hdf5", n, _need_fs(path, fs, f"dataset {channel!r}"), file=path, channel=channel, unit=unit)


def _tdms(path: Path, fs: float | None, channel: str | int | None) -> RecordStream:
    from nptdms import TdmsFile

    with open(path, "rb") as f:
        how, where = segments_end(f, os.fstat(f.fileno()).st_size)
    if how:
        raise InvalidSignalError(f"{path}: the TDMS file is cut short ({how} of the segment at byte {where}): its "
                                 "segments disagree with its declared length; read it whole (shaketable.read_signal) "
                                 "for what it holds")
    try:
        meta = TdmsFile.read_metadata(str(path))
    except Exception as exc:  # npTDMS raises many types on a corrupt file
        raise InputFileError(f"{path}: not a readable TDMS file ({type(exc).__name__}: {exc})") from None
    channels = {f"{g.name}/{c.name}": c for g in meta.groups() for c in g.channels()
                if c.dtype is not None and np.dtype(c.dtype).kind in "fiu"}
    if channel is None:
        if len(channels) != 1:
            names = ", ".join(list(channels)[:5])
            raise InvalidParameterError(f"{path}: holds {len(channels)} numeric channels ({names}); name one as "
                                        "group/channel with channel= (--channel)")
        channel = next(iter(channels))
    if channel not in channels:
        raise InvalidParameterError(f"{path}: no numeric channel {channel!r} (channels: {', '.join(channels)})")
    ch = channels[channel]
    if fs is None:
        increment = ch.properties.get("wf_increment")
        if increment:
            fs = 1.0 / float(increment)
    unit = ch.properties.get("unit_string", "")
    return RecordStream("tdms", len(ch), _need_fs(path, fs, f"channel {channel!r}"), file=path, channel=channel,
                        unit=str(unit))
