"""NumPy ``.npy`` reader: a 1-D array of samples (or 2-D, one column per channel)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .. import _validate
from ..errors import InputFileError
from ._channel import Channel


def read_npy(path, *, column=None, fs=None) -> Channel:
    """Read a ``.npy`` file (never unpickling); ``fs`` is required."""
    from . import check_exists

    path = Path(path)
    check_exists(path)
    if path.stat().st_size == 0:
        raise InputFileError(f"{path}: file is empty")
    try:
        array = np.load(path, allow_pickle=False)
    except (ValueError, OSError, EOFError) as exc:
        raise InputFileError(f"{path}: not a readable .npy array ({exc})") from None
    if array.dtype == bool or not (np.issubdtype(array.dtype, np.integer) or np.issubdtype(array.dtype, np.floating)):
        raise InputFileError(f"{path}: array has dtype {array.dtype}; it must hold real numbers")
    name = path.stem
    if array.ndim == 2:
        index = 0 if column is None else column
        try:
            index = int(index)
        except (TypeError, ValueError):
            raise InputFileError(f"{path}: column {column!r} must be an integer index for a 2-D array") from None
        if not 0 <= index < array.shape[1]:
            raise InputFileError(f"{path}: column index {index} is out of range; the array has columns 0..{array.shape[1] - 1}")
        array = array[:, index]
        name = f"{name}[{index}]"
    elif array.ndim != 1:
        raise InputFileError(f"{path}: array has shape {array.shape}; it must be 1-D (or 2-D, one column per channel)")
    elif column is not None and str(column) not in ("0", name):
        raise InputFileError(f"{path}: a 1-D array has one column (0); got column {column!r}")
    if array.size == 0:
        raise InputFileError(f"{path}: array holds no samples")
    if fs is None:
        raise InputFileError(f"{path}: a .npy file carries no sampling; give the sampling frequency (fs)")
    fs = _validate.positive_float(fs, "fs", "Hz")
    values = array.astype(np.float64)
    if not np.isfinite(values).all():
        k = int(np.flatnonzero(~np.isfinite(values))[0])
        raise InputFileError(f"{path}: sample {k} is {values[k]}; all samples must be finite")
    return Channel(values=values, fs=fs, name=name, source=str(path))
