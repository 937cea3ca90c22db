"""NumPy ``.npy`` reader: a 1-D array of samples (or 2-D, one column per channel)."""

from __future__ import annotations

import math
import tokenize
from pathlib import Path
from typing import IO

import numpy as np

from ..errors import InputFileError
from ._channel import Channel
from ._files import check_exists
from ._messages import reason
from ._table import MAX_MATRIX_CHANNELS, TableEntry, from_channels

# What numpy's .npy header parser raises on a corrupt header besides ValueError: tokenize.TokenError
# (an unterminated Python-2 style header), SyntaxError (numpy.dtype parsing a descr string such as
# "(3,x)f8"), TypeError (sorting the keys of a header dict mixing bytes and str keys).
NPY_ERRORS = (ValueError, OSError, EOFError, tokenize.TokenError, SyntaxError, TypeError)


def npy_reason(exc: BaseException) -> str:
    """Numpy's error on a .npy/.npz as one line; its advice to unpickle a file is not given (never do it).

    Parameters
    ----------
    exc : BaseException
        What numpy raised.

    Returns
    -------
    str
        One line for a message.
    """
    text = reason(exc)
    if "pickled" in text or "allow_pickle" in text:  # object arrays: numpy would have them unpickled
        return "it holds pickled Python objects, which are never loaded: save the samples as numbers"
    return text


def check_declared_size(fp: IO[bytes], available: int, where: str) -> None:
    """Refuse an array whose header declares more data than ``available`` bytes (the file's size).

    ``fp`` is at the start of the ``.npy`` data; numpy would otherwise allocate the declared
    size (terabytes for a corrupt shape) before finding the data missing. Headers numpy cannot
    parse are left for ``numpy.load`` to report.

    Parameters
    ----------
    fp : file object
        Positioned at the start of the ``.npy`` data (after the magic string).
    available : int
        The most bytes the data may take.
    where : str
        What is read (for messages).

    Raises
    ------
    InputFileError
        When the header declares more bytes than ``available``.
    """
    fmt = np.lib.format
    try:
        version = fmt.read_magic(fp)
        if version == (1, 0):
            shape, _, dtype = fmt.read_array_header_1_0(fp)
        elif version in ((2, 0), (3, 0)):  # 3.0 differs from 2.0 only in the header's text encoding
            shape, _, dtype = fmt.read_array_header_2_0(fp)
        else:
            return
    except NPY_ERRORS:
        return
    nbytes = math.prod(shape) * dtype.itemsize
    data = available - fp.tell()
    if any(n < 0 for n in shape) or nbytes > data:
        raise InputFileError(f"{where}: the header declares an array of shape {shape} and type {dtype} "
                             f"({nbytes} bytes) but {max(data, 0)} bytes follow it")


def npy_channels(path: str | Path) -> dict[str, TableEntry]:
    """The channels of a ``.npy`` file as name -> (samples, None, "").

    A 1-D array is one channel named after the file, a 2-D array one per column ``name[0]``,
    ``name[1]``, ... (the longer axis being time, as for the matrices of other containers).
    Never unpickles.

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
    check_exists(path)
    size = path.stat().st_size
    if size == 0:
        raise InputFileError(f"{path}: file is empty")
    try:
        with open(path, "rb") as f:
            check_declared_size(f, size, str(path))
        array = np.load(path, allow_pickle=False)
    except InputFileError:
        raise
    except (tokenize.TokenError, SyntaxError, TypeError) as exc:  # raised parsing the header
        why = exc.args[0] if isinstance(exc, tokenize.TokenError) and exc.args else reason(exc)
        raise InputFileError(f"{path}: not a readable .npy array (its header does not parse: {why})") from None
    except NPY_ERRORS as exc:
        raise InputFileError(f"{path}: not a readable .npy array ({npy_reason(exc)})") from None
    if not isinstance(array, np.ndarray):
        raise InputFileError(f"{path}: not a .npy array (a {type(array).__name__})")
    if array.dtype == bool or not (np.issubdtype(array.dtype, np.integer) or np.issubdtype(array.dtype, np.floating)):
        raise InputFileError(f"{path}: array has dtype {array.dtype}; it must hold real numbers")
    if array.ndim not in (1, 2):
        raise InputFileError(f"{path}: array has shape {array.shape}; it must be 1-D (or 2-D, one column per channel)")
    if array.size == 0:
        raise InputFileError(f"{path}: array holds no samples")
    if array.ndim == 1:
        return {path.stem: TableEntry(array.astype(np.float64), None, "")}
    if array.shape[0] < array.shape[1]:
        array = array.T  # rows as channels, as MATLAB users often store them
    if array.shape[1] > MAX_MATRIX_CHANNELS:
        raise InputFileError(f"{path}: array has shape {array.shape}: {array.shape[1]} channels side by side is more "
                             f"than {MAX_MATRIX_CHANNELS}; is it one channel per column (or per row)?")
    return {f"{path.stem}[{j}]": TableEntry(array[:, j].astype(np.float64), None, "") for j in range(array.shape[1])}


def read_npy(path: str | Path, *, column: str | int | None = None, fs: float | None = None) -> Channel:
    """One channel of a ``.npy`` file (see :func:`npy_channels`), by name (``name[1]``) or index.

    ``fs`` is required (a .npy file carries no sampling).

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
    return from_channels(npy_channels(path), column, fs, path)
